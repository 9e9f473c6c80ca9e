#include "hyservo/registry.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace hyservo {

namespace {

template <class Spec>
std::vector<const Spec*> sorted(const std::vector<std::unique_ptr<Spec>>& specs) {
  std::vector<const Spec*> out;
  out.reserve(specs.size());
  for (const auto& s : specs) out.push_back(s.get());
  std::sort(out.begin(), out.end(), [](const Spec* a, const Spec* b) {
    return a->order != b->order ? a->order < b->order : a->name < b->name;
  });
  return out;
}

bool valid_name(const std::string& n) {
  return !n.empty() && std::all_of(n.begin(), n.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

void check_fields(const std::string& what, const std::vector<FieldInfo>& fields) {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const FieldInfo& f = fields[i];
    if (f.name.empty())
      throw std::invalid_argument(what + ": field " + std::to_string(i) + " has no name");
    for (std::size_t j = 0; j < i; ++j) {
      if (fields[j].name == f.name) {
        throw std::invalid_argument(what + ": field '" + std::string(f.name) + "' declared twice");
      }
    }
    if (f.default_value && !f.range.contains(*f.default_value)) {
      throw std::invalid_argument(what + ": the default of '" + std::string(f.name) + "' (" +
                                  format_number(*f.default_value) + ") is outside its range " +
                                  f.range.describe(f.unit));
    }
  }
}

}  // namespace

const char* abi_tag() noexcept {
  return HYSERVO_ABI_TAG_STRING;
}

Registry& Registry::instance() {
  static Registry registry;
  return registry;
}

void Registry::add_controller(ControllerSpec spec) {
  const std::string what = "controller '" + spec.name + "'";
  if (!valid_name(spec.name)) {
    throw std::invalid_argument(what + ": a name is lower-case letters, digits and '_'");
  }
  if (!spec.make) throw std::invalid_argument(what + ": no factory");
  check_fields(what, spec.fields);
  if (spec.label.empty()) spec.label = spec.name;
  std::lock_guard lock(mutex_);
  for (const auto& c : controllers_) {
    if (c->name == spec.name) throw std::invalid_argument(what + " is registered already");
  }
  controllers_.push_back(std::make_unique<ControllerSpec>(std::move(spec)));
}

void Registry::add_plant(PlantSpec spec) {
  const std::string what = "plant model '" + spec.name + "'";
  if (!valid_name(spec.name)) {
    throw std::invalid_argument(what + ": a name is lower-case letters, digits and '_'");
  }
  if (!spec.make) throw std::invalid_argument(what + ": no factory");
  check_fields(what, spec.fields);
  std::lock_guard lock(mutex_);
  for (const auto& p : plants_) {
    if (p->name == spec.name) throw std::invalid_argument(what + " is registered already");
  }
  plants_.push_back(std::make_unique<PlantSpec>(std::move(spec)));
}

void Registry::remove_controller(std::string_view name) {
  std::lock_guard lock(mutex_);
  std::erase_if(controllers_, [&](const auto& c) { return c->name == name; });
  std::erase_if(controller_plugins_, [&](const auto& c) { return c.first == name; });
}

const ControllerSpec* Registry::controller(std::string_view name) const {
  std::lock_guard lock(mutex_);
  for (const auto& c : controllers_) {
    if (c->name == name) return c.get();
  }
  return nullptr;
}

const PlantSpec* Registry::plant(std::string_view name) const {
  std::lock_guard lock(mutex_);
  for (const auto& p : plants_) {
    if (p->name == name) return p.get();
  }
  return nullptr;
}

std::vector<const ControllerSpec*> Registry::controllers() const {
  std::lock_guard lock(mutex_);
  return sorted(controllers_);
}

std::vector<const PlantSpec*> Registry::plants() const {
  std::lock_guard lock(mutex_);
  return sorted(plants_);
}

std::vector<std::string> Registry::controller_names() const {
  std::vector<std::string> out;
  for (const ControllerSpec* c : controllers()) out.push_back(c->name);
  return out;
}

std::vector<std::string> Registry::plant_names() const {
  std::vector<std::string> out;
  for (const PlantSpec* p : plants()) out.push_back(p->name);
  return out;
}

void Registry::load_plugin(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(path, ec);
  const std::string key = ec ? path.string() : canonical.string();
  {
    std::lock_guard lock(mutex_);
    if (std::find(plugins_.begin(), plugins_.end(), key) != plugins_.end()) return;
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    throw std::runtime_error(
        "plugin " + path.string() +
        (std::filesystem::is_directory(st) ? ": is a folder, not a shared library (.so)"
         : std::filesystem::exists(st)     ? ": is not a regular file (expected a shared library)"
                                           : ": no such file"));
  }
  // A path without a slash would make dlopen search the library path: always give one.
  const std::string open_path = path.has_parent_path() ? path.string() : "./" + path.string();
  void* handle = ::dlopen(open_path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    throw std::runtime_error("plugin " + path.string() + ": cannot load: " + ::dlerror() +
                             " (was it built against this hyservo, " + abi_tag() + "?)");
  }
  using TagFn = const char* (*)();
  using RegisterFn = void (*)(Registry*);
  auto tag_fn = reinterpret_cast<TagFn>(::dlsym(handle, "hyservo_plugin_abi_tag"));
  auto register_fn = reinterpret_cast<RegisterFn>(::dlsym(handle, "hyservo_plugin_register"));
  if (!tag_fn || !register_fn) {
    ::dlclose(handle);
    throw std::runtime_error("plugin " + path.string() +
                             ": not a hyservo plugin (no HYSERVO_PLUGIN entry point)");
  }
  const std::string tag = tag_fn();
  if (tag != abi_tag()) {
    ::dlclose(handle);
    throw std::runtime_error("plugin " + path.string() + ": built against '" + tag +
                             "', but this is '" + abi_tag() +
                             "'; rebuild the plugin against this hyservo");
  }
  // A registration that fails takes back what it had registered: a plugin is in whole or not at
  // all. The handle stays open (code of the plugin may still be referenced by the caller).
  const std::vector<std::string> controllers_before = controller_names();
  const std::vector<std::string> plants_before = plant_names();
  auto roll_back = [&] {
    std::lock_guard lock(mutex_);
    auto added = [](const auto& before, const std::string& name) {
      return std::find(before.begin(), before.end(), name) == before.end();
    };
    std::erase_if(controllers_, [&](const auto& c) { return added(controllers_before, c->name); });
    std::erase_if(plants_, [&](const auto& p) { return added(plants_before, p->name); });
  };
  try {
    register_fn(this);
  } catch (const std::exception& e) {
    roll_back();
    throw std::runtime_error("plugin " + path.string() + ": registration failed: " + e.what());
  } catch (...) {
    roll_back();
    throw std::runtime_error("plugin " + path.string() +
                             ": registration failed: it threw something that is not a "
                             "std::exception");
  }
  std::lock_guard lock(mutex_);
  plugins_.push_back(key);  // never dlclose'd: its specs and code live as long as the process
  for (const auto& c : controllers_) {
    if (std::find(controllers_before.begin(), controllers_before.end(), c->name) ==
        controllers_before.end()) {
      controller_plugins_.emplace_back(c->name, key);
    }
  }
}

std::optional<std::string> Registry::plugin_of(std::string_view controller) const {
  std::lock_guard lock(mutex_);
  for (const auto& [name, plugin] : controller_plugins_) {
    if (name == controller) return plugin;
  }
  return std::nullopt;
}

namespace {
// "unknown <what> 'x'; did you mean 'y'? (registered: a, b)"
[[noreturn]] void throw_unknown(const char* what, std::string_view name,
                                const std::vector<std::string>& known) {
  std::string list;
  for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
  const std::string near = nearest_name(name, known);
  throw std::invalid_argument("unknown " + std::string(what) + " '" + std::string(name) + "'" +
                              (near.empty() ? "" : "; did you mean '" + near + "'?") +
                              " (registered: " + list + ")");
}
}  // namespace

const ControllerSpec& controller_spec(std::string_view name) {
  if (const ControllerSpec* c = Registry::instance().controller(name)) return *c;
  throw_unknown("controller", name, Registry::instance().controller_names());
}

const PlantSpec& plant_spec(std::string_view name) {
  if (const PlantSpec* p = Registry::instance().plant(name)) return *p;
  throw_unknown("plant model", name, Registry::instance().plant_names());
}

namespace {
const char* kind_name(FieldKind k) noexcept {
  switch (k) {
    case FieldKind::integer:
      return "integer";
    case FieldKind::boolean:
      return "boolean";
    case FieldKind::choice:
      return "choice";
    case FieldKind::real:
      break;
  }
  return "real";
}
}  // namespace

nlohmann::json field_json(const FieldInfo& f) {
  nlohmann::json j{{"name", f.name},           {"unit", f.unit}, {"range", describe_range(f)},
                   {"required", f.required()}, {"doc", f.doc},   {"kind", kind_name(f.kind)}};
  if (f.kind == FieldKind::choice) {
    j["choices"] = std::vector<std::string>(f.choices.begin(), f.choices.end());
  }
  auto end = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  j["min"] = end(f.range.lo);
  j["max"] = end(f.range.hi);
  j["min_open"] = f.range.lo_open;
  j["max_open"] = f.range.hi_open;
  j["default"] = nullptr;
  if (f.default_value && f.kind == FieldKind::boolean) {
    j["default"] = *f.default_value != 0.0;
  } else if (f.default_value && f.kind == FieldKind::choice) {
    j["default"] = std::string(f.choices[static_cast<std::size_t>(*f.default_value)]);
  } else if (f.default_value) {
    j["default"] = *f.default_value;
  }
  if (f.tune != TuneScale::none) j["tunable"] = f.tune == TuneScale::log ? "log" : "up_to_u_sat";
  if (f.volt_gain) j["volt_gain"] = true;
  return j;
}

nlohmann::json controllers_json() {
  nlohmann::json out = nlohmann::json::array();
  for (const ControllerSpec* c : Registry::instance().controllers()) {
    nlohmann::json fields = nlohmann::json::array();
    for (const FieldInfo& f : c->fields) fields.push_back(field_json(f));
    out.push_back({{"name", c->name},
                   {"label", c->label},
                   {"description", c->description},
                   {"color", c->color},
                   {"line_style", c->line_style},
                   {"fields", fields}});
  }
  return out;
}

nlohmann::json plants_json() {
  nlohmann::json out = nlohmann::json::array();
  for (const PlantSpec* p : Registry::instance().plants()) {
    nlohmann::json fields = nlohmann::json::array();
    for (const FieldInfo& f : plant_parameter_fields()) fields.push_back(field_json(f));
    for (const FieldInfo& f : p->fields) fields.push_back(field_json(f));
    out.push_back({{"name", p->name}, {"description", p->description}, {"fields", fields}});
  }
  return out;
}

}  // namespace hyservo
