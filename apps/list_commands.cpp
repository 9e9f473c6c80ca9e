// hyservo controllers / hyservo plants: what the registry holds, every field with its unit,
// range, default and doc.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "hyservo/hyservo.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {
namespace {

void print_fields(std::span<const FieldInfo> fields) {
  for (const FieldInfo& f : fields) {
    const std::string def = f.default_value ? format_number(*f.default_value) : "required";
    std::printf("    %-28s %-10s %-22s %-10s %s\n", std::string(f.name).c_str(),
                f.unit.empty() ? "-" : std::string(f.unit).c_str(), describe_range(f).c_str(),
                def.c_str(), std::string(f.doc).c_str());
  }
}

}  // namespace

std::string controllers_help() {
  std::string list;
  for (const std::string& n : Registry::instance().controller_names()) {
    list += (list.empty() ? "" : ", ") + n;
  }
  return "registered: " + list + " (and any a --plugin adds; `hyservo controllers` lists them)";
}

int list_command(bool plants, bool as_json) {
  if (as_json) {
    std::cout << (plants ? plants_json() : controllers_json()).dump(2) << "\n";
    return kExitOk;
  }
  if (plants) {
    for (const PlantSpec* p : Registry::instance().plants()) {
      std::printf("%s: %s\n", p->name.c_str(), p->description.c_str());
      print_fields(plant_parameter_fields());
      print_fields(p->fields);
    }
    return kExitOk;
  }
  for (const ControllerSpec* c : Registry::instance().controllers()) {
    std::printf("%s (%s): %s\n", c->name.c_str(), c->label.c_str(), c->description.c_str());
    print_fields(c->fields);
  }
  return kExitOk;
}

}  // namespace hyservo::cli
