// A plugin as one built against another hyservo would look: its ABI tag names another version.
// The loader must refuse it before calling anything else of it; if it ever registered, the
// process would abort here, failing the test loudly.
#include <cstdlib>

#include "hyservo/registry.hpp"

extern "C" __attribute__((visibility("default"))) const char* hyservo_plugin_abi_tag() {
  return "hyservo 0.0.1 cxxabi 1 glibcxx-dual-abi 0";
}

extern "C" __attribute__((visibility("default"))) void hyservo_plugin_register(hyservo::Registry*) {
  std::abort();
}
