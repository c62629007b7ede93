// The fuzz build compiles tinygltf (Debian's header) itself, so that its JSON and buffer parsing is
// instrumented for coverage and the sanitizers; the normal build links Debian's libtinygltf.
#define TINYGLTF_IMPLEMENTATION
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <tiny_gltf.h>
