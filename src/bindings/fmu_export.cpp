#include "hyservo/bindings/fmu.hpp"

#include <dlfcn.h>
#include <zip.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "hyservo/core/version.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/scenario/document.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {
namespace {

// The value of a dotted key as the scenario file writes it, else its declared default.
std::optional<double> written_or_default(const nlohmann::json& doc, const std::string& key) {
  const nlohmann::json* node = &doc;
  std::stringstream ks(key);
  for (std::string part; std::getline(ks, part, '.');) {
    if (!node->is_object() || !node->contains(part)) {
      node = nullptr;
      break;
    }
    node = &(*node)[part];
  }
  if (node && node->is_number()) return node->get<double>();
  if (const std::optional<FieldInfo> f = scenario_key_field(key))
    return f->default_value.optional();
  return std::nullopt;
}

FmuVariable real(std::string name, FmuCausality c, FmuRole r, std::optional<double> start,
                 std::string unit, std::string doc) {
  FmuVariable v;
  v.name = std::move(name);
  v.causality = c;
  v.role = r;
  v.start = start;
  v.unit = std::move(unit);
  v.description = std::move(doc);
  return v;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Shortest round-trip text: a start value in the XML is the scenario's double exactly.
std::string number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void add_controller_variables(std::vector<FmuVariable>& vars, const Scenario& s,
                              const nlohmann::json& doc, const FmuOptions& o) {
  const ControllerSpec& spec = controller_spec(o.controller);
  if (!s.find_controller(o.controller)) {
    throw ScenarioError(s.source + ": the scenario does not define [controllers." + o.controller +
                        "]: its gains are the FMU's parameters");
  }
  for (const FieldInfo& f : spec.fields) {
    vars.push_back(
        real(std::string(f.name), FmuCausality::parameter, FmuRole::gain,
             written_or_default(doc, "controllers." + o.controller + "." + std::string(f.name)),
             std::string(f.unit), std::string(f.doc)));
  }
  using C = FmuCausality;
  using R = FmuRole;
  vars.push_back(real("x1_m", C::input, R::measurement, 0.0, "m", "measured position y"));
  vars.push_back(real("x2_m_per_s", C::input, R::measurement, 0.0, "m/s", "measured velocity"));
  vars.push_back(
      real("x3_m_per_s2", C::input, R::measurement, 0.0, "m/s^2", "measured acceleration"));
  vars.push_back(real("pL_Pa", C::input, R::measurement, 0.0, "Pa", "load pressure P_L"));
  vars.push_back(real("u_applied_V", C::input, R::measurement, 0.0, "V",
                      "the previous period's input after the actuator limit"));
  if (o.reference_inputs) {
    vars.push_back(real("x1d_m", C::input, R::reference, 0.0, "m", "desired position"));
    vars.push_back(real("x1d_m_per_s", C::input, R::reference, 0.0, "m/s", "its derivative"));
    vars.push_back(real("x1d_m_per_s2", C::input, R::reference, 0.0, "m/s^2", "2nd derivative"));
    vars.push_back(real("x1d_m_per_s3", C::input, R::reference, 0.0, "m/s^3", "3rd derivative"));
  }
  vars.push_back(real("u_cmd_V", C::output, R::command, std::nullopt, "V",
                      "command for [t_k, t_k+1), before the actuator limit"));
  if (!o.reference_inputs) {
    vars.push_back(real("x1d_m", C::output, R::reference_output, std::nullopt, "m",
                        "the scenario's desired position at t_k"));
  }
  const auto c = make_controller(s, o.controller);
  for (const char* n : c->internal_names()) {
    vars.push_back(real(n, C::output, R::internal, std::nullopt, "", "internal signal"));
  }
}

void add_plant_variables(std::vector<FmuVariable>& vars, const Scenario& s,
                         const nlohmann::json& doc) {
  using C = FmuCausality;
  using R = FmuRole;
  auto add_fields = [&](std::span<const FieldInfo> fields) {
    for (const FieldInfo& f : fields) {
      vars.push_back(real(std::string(f.name), C::parameter, R::plant_parameter,
                          written_or_default(doc, "plant." + std::string(f.name)),
                          std::string(f.unit), std::string(f.doc)));
    }
  };
  add_fields(plant_parameter_fields());
  add_fields(plant_spec(s.plant_model).fields);
  FmuVariable force;
  force.name = "scenario_force";
  force.causality = C::parameter;
  force.role = R::scenario_force;
  force.boolean = true;
  force.start = 1.0;
  force.description = "apply the scenario's disturbance inside (f_N adds to it)";
  vars.push_back(force);
  vars.push_back(real("u_V", C::input, R::plant_input, 0.0, "V", "valve input, held"));
  vars.push_back(real("f_N", C::input, R::plant_input, 0.0, "N", "external load force, held"));
  vars.push_back(real("x1_m", C::output, R::state_output, std::nullopt, "m", "position y"));
  vars.push_back(real("x2_m_per_s", C::output, R::state_output, std::nullopt, "m/s", "velocity"));
  vars.push_back(
      real("x3_m_per_s2", C::output, R::state_output, std::nullopt, "m/s^2", "acceleration"));
  vars.push_back(real("pL_Pa", C::output, R::state_output, std::nullopt, "Pa", "load pressure"));
  const Measurement m = make_plant(s).open_loop(Disturbance{}, s.simulation)->measure(0.0);
  if (!std::isnan(m.p1_Pa)) {
    vars.push_back(real("p1_Pa", C::output, R::state_output, std::nullopt, "Pa", "chamber 1"));
    vars.push_back(real("p2_Pa", C::output, R::state_output, std::nullopt, "Pa", "chamber 2"));
  }
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot read");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// The directory of the loaded hyservo library.
std::filesystem::path library_file() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&fmu_guid), &info) == 0 || !info.dli_fname) {
    throw std::runtime_error("export-fmu: cannot locate the hyservo library");
  }
  return std::filesystem::canonical(info.dli_fname);
}

std::filesystem::path fmu_binary(const std::filesystem::path& lib) {
  for (const auto& p : {lib.parent_path() / "hyservo" / "hyservo_fmu.so",
                        lib.parent_path() / "fmu" / "hyservo_fmu.so"}) {
    if (std::filesystem::exists(p)) return p;
  }
  throw std::runtime_error("export-fmu: the FMU binary hyservo_fmu.so is not beside " +
                           lib.string() + " (in hyservo/ or fmu/); was it built?");
}

}  // namespace

std::string fmu_model_identifier(const FmuOptions& o) {
  return o.kind == FmuKind::plant ? "hyservo_plant" : "hyservo_" + o.controller;
}

std::string fmu_options_text(const FmuOptions& o) {
  return std::string(o.kind == FmuKind::plant ? "plant" : "controller") + "\n" + o.controller +
         "\n" + (o.reference_inputs ? "reference_inputs" : "internal_reference") + "\n";
}

FmuOptions fmu_options_from_text(const std::string& text) {
  std::istringstream in(text);
  std::string kind, controller, reference;
  std::getline(in, kind);
  std::getline(in, controller);
  std::getline(in, reference);
  if ((kind != "plant" && kind != "controller") ||
      (reference != "reference_inputs" && reference != "internal_reference")) {
    throw std::invalid_argument("hyservo_fmu.txt: not an FMU options file");
  }
  return {kind == "plant" ? FmuKind::plant : FmuKind::controller, controller,
          reference == "reference_inputs"};
}

std::vector<FmuVariable> fmu_variables(const std::string& text, const std::string& source,
                                       const FmuOptions& o) {
  return fmu_variables(parse_scenario(text, source), text, source, o);
}

std::vector<FmuVariable> fmu_variables(const Scenario& s, const std::string& text,
                                       const std::string& source, const FmuOptions& o) {
  const nlohmann::json doc = scenario_document(text, source, {});
  std::vector<FmuVariable> vars;
  if (o.kind == FmuKind::controller) {
    if (const auto plugin = Registry::instance().plugin_of(o.controller)) {
      throw std::invalid_argument(
          "controller " + o.controller + " comes from the plugin " + *plugin +
          "; an FMU carries hyservo's own controllers only (its binary does not load plugins), "
          "so it would fail at fmi2Instantiate: export a built-in controller");
    }
    add_controller_variables(vars, s, doc, o);
  } else {
    add_plant_variables(vars, s, doc);
  }
  for (std::size_t i = 0; i < vars.size(); ++i) vars[i].value_reference = static_cast<unsigned>(i);
  return vars;
}

std::string fmu_guid(const std::string& text, const FmuOptions& o) {
  std::uint64_t h = 14695981039346656037ULL;
  for (const std::string& part : {text, fmu_options_text(o), std::string(kVersion)}) {
    for (const char c : part) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "{%08x-%04x-%04x-%04x-%012llx}", static_cast<unsigned>(h >> 32),
                static_cast<unsigned>(h >> 16) & 0xffffU, static_cast<unsigned>(h) & 0xffffU,
                static_cast<unsigned>(h >> 48),
                static_cast<unsigned long long>(h & 0xffffffffffffULL));
  return buf;
}

std::string fmu_model_description(const std::string& text, const std::string& source,
                                  const FmuOptions& o) {
  const Scenario s = parse_scenario(text, source);
  const std::vector<FmuVariable> vars = fmu_variables(s, text, source, o);
  const std::string id = fmu_model_identifier(o);
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"" << id << "\" guid=\""
    << fmu_guid(text, o) << "\"\n  description=\""
    << xml_escape((o.kind == FmuKind::plant ? "hyservo plant '" + s.plant_model + "'"
                                            : "hyservo controller '" + o.controller + "'") +
                  " of scenario " + s.name)
    << "\"\n  generationTool=\"hyservo " << kVersion
    << "\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n"
    << "  <CoSimulation modelIdentifier=\"" << id
    << "\" canHandleVariableCommunicationStepSize=\"false\" "
       "canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" "
       "canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" "
       "providesDirectionalDerivative=\"false\"/>\n";
  std::vector<std::string> units;
  for (const FmuVariable& v : vars) {
    if (!v.unit.empty() && std::find(units.begin(), units.end(), v.unit) == units.end()) {
      units.push_back(v.unit);
    }
  }
  x << "  <UnitDefinitions>\n";
  for (const std::string& u : units) {
    const std::string base = fmu_base_unit(u);
    x << "    <Unit name=\"" << xml_escape(u) << "\""
      << (base.empty() ? "/>\n" : ">" + base + "</Unit>\n");
  }
  x << "  </UnitDefinitions>\n"
    << "  <DefaultExperiment startTime=\"0\" stopTime=\"" << number(s.simulation.horizon_s)
    << "\" stepSize=\"" << number(s.simulation.period_s) << "\"/>\n  <ModelVariables>\n";
  for (const FmuVariable& v : vars) {
    x << "    <ScalarVariable name=\"" << xml_escape(v.name) << "\" valueReference=\""
      << v.value_reference << "\" description=\"" << xml_escape(v.description) << "\"";
    if (v.causality == FmuCausality::parameter) {
      x << " causality=\"parameter\" variability=\"fixed\" initial=\"exact\">\n";
    } else if (v.causality == FmuCausality::input) {
      x << " causality=\"input\" variability=\"continuous\">\n";
    } else {
      x << " causality=\"output\" variability=\"discrete\" initial=\"calculated\">\n";
    }
    if (v.boolean) {
      x << "      <Boolean start=\"" << (v.start.value_or(0.0) != 0.0 ? "true" : "false")
        << "\"/>\n";
    } else {
      x << "      <Real";
      if (!v.unit.empty()) x << " unit=\"" << xml_escape(v.unit) << "\"";
      if (v.start) x << " start=\"" << number(*v.start) << "\"";
      x << "/>\n";
    }
    x << "    </ScalarVariable>\n";
  }
  x << "  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n";
  for (const FmuVariable& v : vars) {
    if (v.causality == FmuCausality::output) {
      x << "      <Unknown index=\"" << v.value_reference + 1 << "\"/>\n";
    }
  }
  x << "    </Outputs>\n    <InitialUnknowns>\n";
  for (const FmuVariable& v : vars) {
    if (v.causality == FmuCausality::output) {
      x << "      <Unknown index=\"" << v.value_reference + 1 << "\"/>\n";
    }
  }
  x << "    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n";
  return x.str();
}

namespace {

std::string documentation(const std::string& text, const std::string& source, const FmuOptions& o) {
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>" << fmu_model_identifier(o)
    << "</title></head><body><h1>" << fmu_model_identifier(o) << "</h1><p>Exported by hyservo "
    << kVersion << " from " << xml_escape(source)
    << ". One communication step is the controller period; see hyservo's docs/fmu.md for the "
       "sampling semantics.</p><table><tr><th>name</th><th>causality</th><th>unit</th>"
       "<th>start</th><th>meaning</th></tr>";
  for (const FmuVariable& v : fmu_variables(text, source, o)) {
    const char* c = v.causality == FmuCausality::parameter ? "parameter"
                    : v.causality == FmuCausality::input   ? "input"
                                                           : "output";
    h << "<tr><td>" << xml_escape(v.name) << "</td><td>" << c << "</td><td>" << xml_escape(v.unit)
      << "</td><td>" << (v.start ? number(*v.start) : "") << "</td><td>"
      << xml_escape(v.description) << "</td></tr>";
  }
  h << "</table></body></html>\n";
  return h.str();
}

struct ZipCloser {
  void operator()(zip_t* z) const noexcept { zip_discard(z); }
};

}  // namespace

std::filesystem::path export_fmu(const std::string& text, const std::string& source,
                                 const FmuOptions& o, const std::filesystem::path& dir) {
  const std::string id = fmu_model_identifier(o);
  // Everything that can fail on the input is done before anything is written.
  const std::vector<std::pair<std::string, std::string>> entries = {
      {"modelDescription.xml", fmu_model_description(text, source, o)},
      {"resources/scenario.toml", text},
      {"resources/hyservo_fmu.txt", fmu_options_text(o)},
      {"documentation/index.html", documentation(text, source, o)}};
  const std::filesystem::path lib = library_file();
  const std::string binary = read_file(fmu_binary(lib));
  const std::string library = read_file(lib);
  std::string soname =
      "libhyservo.so." + std::to_string(kVersionMajor) + "." + std::to_string(kVersionMinor);

  std::filesystem::path target = dir / (id + ".fmu");
  // Two exports of one FMU never write the same temporary, and a killed export's is a leftover a
  // results folder removes (temporary_beside).
  const std::filesystem::path partial = temporary_beside(target);
  int err = 0;
  std::unique_ptr<zip_t, ZipCloser> z(zip_open(partial.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err));
  if (!z) throw std::runtime_error(partial.string() + ": cannot create the archive");
  auto add = [&](const std::string& name, const std::string& data) {
    zip_source_t* src = zip_source_buffer(z.get(), data.data(), data.size(), 0);
    if (!src || zip_file_add(z.get(), name.c_str(), src, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8) < 0) {
      if (src) zip_source_free(src);
      throw std::runtime_error(partial.string() + ": cannot add " + name);
    }
  };
  for (const auto& [name, data] : entries) add(name, data);
  add("binaries/linux64/" + id + ".so", binary);
  add("binaries/linux64/" + soname, library);
  if (zip_close(z.get()) != 0) {
    throw std::runtime_error(partial.string() +
                             ": cannot write the archive: " + zip_strerror(z.get()));
  }
  (void)z.release();
  std::filesystem::rename(partial, target);
  return target;
}

}  // namespace hyservo
