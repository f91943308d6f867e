// Fixture of check_link_graph.cmake: a drivers file that includes core only.
#include "tilam/core/session.h"
