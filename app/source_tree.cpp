// The source tree's path is compiled into this unit alone (app/CMakeLists.txt): every other
// object of the program is then the same whichever folder the checkout is in, and ccache
// serves a clone in another folder (CI's) from the objects of this one.
#include "app/source_tree.h"

namespace devo::app {

std::filesystem::path SourceTree() { return DEVO_SOURCE_DIR; }

std::filesystem::path BundledModel() { return SourceTree() / "models" / "devnet_r18_k24_96x320"; }

}  // namespace devo::app
