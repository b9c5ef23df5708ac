#pragma once
// Where an installed gvio keeps its data (`cmake --install`: <prefix>/bin/gvio beside
// <prefix>/share/gvio/{configs,models,web}).
#include <string>

namespace gvio {

// <prefix>/share/gvio for the running program at <prefix>/bin/..., or "" when that folder
// does not exist (a build tree, or a program not installed with gvio).
std::string installedShareDir();

}  // namespace gvio
