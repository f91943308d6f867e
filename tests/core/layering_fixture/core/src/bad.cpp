#include <QString>
#include "tilam/core/result.h"
