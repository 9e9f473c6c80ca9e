// A plugin whose registration fails half-way, with something that is not a std::exception: it
// registers a controller, then throws an int. The loader must report it and take the controller
// back (a plugin is loaded in whole or not at all).
#include <memory>
#include <string>

#include "hyservo/registry.hpp"

namespace {
hyservo::ControllerSpec half_registered_spec() {
  hyservo::ControllerSpec spec;
  spec.name = std::string("half_registered");
  spec.label = std::string("half");
  spec.description = std::string("registered by a plugin whose registration then fails");
  spec.make = [](const hyservo::ControllerContext&,
                 hyservo::GainValues) -> std::unique_ptr<hyservo::Controller> { return nullptr; };
  return spec;
}
}  // namespace

HYSERVO_PLUGIN(registry) {
  registry.add_controller(half_registered_spec());
  throw 42;  // NOLINT(hicpp-exception-baseclass): what the loader must survive
}
