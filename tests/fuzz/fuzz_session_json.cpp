// Session manifests (session.json): parseSessionManifest. A manifest that parses formats (it passed
// validate()), and the formatted text parses back to the same text.

#include <string>

#include "fuzz_check.h"
#include "tilam/io/session_store.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tilam;
  constexpr std::string_view kSource = "fuzz/session.json";
  fuzz::requireContract(
      parseSessionManifest(fuzz::bytesOf(data, size), kSource), kSource, [](const SessionManifest& manifest) {
        const Result<std::string> text = formatSessionManifest(manifest);
        fuzz::require(static_cast<bool>(text), "a parsed manifest does not format");
        const Result<SessionManifest> again = parseSessionManifest(*text, "formatted");
        fuzz::require(static_cast<bool>(again), "the formatted manifest does not parse");
        const Result<std::string> text_again = formatSessionManifest(*again);
        fuzz::require(text_again && *text_again == *text, "the formatted manifest reads back to another manifest");
      });
  return 0;
}
