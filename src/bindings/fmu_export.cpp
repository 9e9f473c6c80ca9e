// An FMU archive: its model description, its documentation and the zip (libzip), with the FMU
// binary and libhyservo_core inside. The variables and the GUID are fmu_variables.cpp's.
#include "hyservo/bindings/fmu.hpp"

#include <dlfcn.h>
#include <zip.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "hyservo/core/version.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {
namespace {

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

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot read");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// The loaded core library (fmu_guid is one of its functions): what the FMU binary links.
std::filesystem::path library_file() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&fmu_guid), &info) == 0 || !info.dli_fname) {
    throw std::runtime_error("export-fmu: cannot locate the hyservo core library");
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
      "libhyservo_core.so." + std::to_string(kVersionMajor) + "." + std::to_string(kVersionMinor);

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
