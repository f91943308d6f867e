// Fixture of check_link_graph.cmake: a command line that includes core and io.
#include "tilam/core/session.h"
#include "tilam/io/session_store.h"
