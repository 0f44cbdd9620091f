#include "fas/baker/version.h"

namespace fas {

const char* versionString() { return "fas " FAS_VERSION; }

}  // namespace fas
