// The build's paths are compiled into this unit alone (tests/CMakeLists.txt): every test object
// is then the same whichever folder the checkout is in, and ccache serves a clone in another
// folder (CI's) from the objects of this one.
#include "tests/support/build_paths.h"

namespace devo::testing {

const char* SourceDir() { return DEVO_SOURCE_DIR; }

const char* DevoBinary() { return DEVO_BINARY; }

const char* SharedDataDir() { return DEVO_SHARED_DATA; }

}  // namespace devo::testing
