#include "tilam/core/result.h"
