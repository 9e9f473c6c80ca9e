// libFuzzer target: the FMU's FMI 2.0 functions (src/bindings/fmu/, linked in) called in a fuzzed
// order with fuzzed values, as a master that gets the call sequence or the values wrong would.
// The input's first byte picks one of ten FMUs (the six controllers, SRISE with reference inputs,
// the plant of three scenarios), the next how it is instantiated (right, a wrong GUID, a bad
// resource URI, model exchange); then each byte is a call and its arguments follow it: a time or
// value is one of sixteen telling numbers or eight raw bytes, a value reference a valid one or
// raw. What must hold, besides no crash, no sanitizer report and no hang:
// - every status is one of FMI's, never fmi2Fatal, and every fmi2Error comes with a message
//   through the logger during that call (a master learns why);
// - after a doStep that returns fmi2OK every Real output is finite (a NaN is an error, not data);
// - fmi2LastSuccessfulTime is the count of successful steps times T_s;
// - the same calls give the same statuses and values, bit for bit (one input in four is played
//   twice).
#include <unistd.h>

#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../../src/bindings/fmu/fmi2.h"
#include "hyservo/bindings/fmu.hpp"
#include "hyservo/scenario/scenario.hpp"

extern "C" {
fmi2Component fmi2Instantiate(fmi2String, fmi2Type, fmi2String, fmi2String,
                              const fmi2CallbackFunctions*, fmi2Boolean, fmi2Boolean);
void fmi2FreeInstance(fmi2Component);
fmi2Status fmi2SetDebugLogging(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
fmi2Status fmi2SetupExperiment(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                               fmi2Real);
fmi2Status fmi2EnterInitializationMode(fmi2Component);
fmi2Status fmi2ExitInitializationMode(fmi2Component);
fmi2Status fmi2Terminate(fmi2Component);
fmi2Status fmi2Reset(fmi2Component);
fmi2Status fmi2GetReal(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
fmi2Status fmi2SetReal(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
fmi2Status fmi2GetBoolean(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
fmi2Status fmi2SetBoolean(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]);
fmi2Status fmi2GetInteger(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
fmi2Status fmi2DoStep(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
fmi2Status fmi2CancelStep(fmi2Component);
fmi2Status fmi2GetRealStatus(fmi2Component, const fmi2StatusKind, fmi2Real*);
fmi2Status fmi2GetBooleanStatus(fmi2Component, const fmi2StatusKind, fmi2Boolean*);
fmi2Status fmi2GetFMUstate(fmi2Component, fmi2FMUstate*);
}

namespace {

namespace fs = std::filesystem;

struct Fmu {
  std::string uri, guid;
  double period_s = 0;
  std::vector<hyservo::FmuVariable> vars;
};

std::vector<Fmu> g_fmus;
fs::path g_root;
int g_messages = 0;  // logger calls during the current FMI call

void logger(fmi2ComponentEnvironment, fmi2String instance, fmi2Status status, fmi2String category,
            fmi2String format, ...) {
  if (!instance || !category || !format || status < fmi2OK || status > fmi2Pending) std::abort();
  char text[4096];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  if (n <= 0) std::abort();  // an empty message tells the master nothing
  ++g_messages;
}

const fmi2CallbackFunctions kCallbacks = {logger, nullptr, nullptr, nullptr, nullptr};

void remove_root() {
  std::error_code ec;
  fs::remove_all(g_root, ec);
}

void add_fmu(const std::string& scenario_file, const hyservo::FmuOptions& options) {
  const fs::path source = fs::path(HYSERVO_SOURCE_DIR) / "scenarios" / scenario_file;
  std::ifstream in(source);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // A horizon of 0.5 s instead of 20 s: the flow gain's sizing scans the reference over it at
  // every parse (instantiation and initialization), the bulk of an input's time otherwise; the
  // FMU steps on past the horizon all the same.
  for (std::size_t at; (at = text.find("horizon_s = 20.0")) != std::string::npos;) {
    text.replace(at, 16, "horizon_s = 0.5 ");
  }
  const fs::path dir = g_root / std::to_string(g_fmus.size());
  fs::create_directories(dir);
  std::ofstream(dir / "scenario.toml") << text;
  std::ofstream(dir / "hyservo_fmu.txt") << hyservo::fmu_options_text(options);
  Fmu f;
  f.uri = "file://" + dir.string();
  f.guid = hyservo::fmu_guid(text, options);
  f.vars = hyservo::fmu_variables(text, (dir / "scenario.toml").string(), options);
  f.period_s = hyservo::parse_scenario(text, source.string()).simulation.period_s;
  g_fmus.push_back(std::move(f));
}

// The bytes of one input, read as calls and their arguments; past the end, zeros.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool done() const { return at_ >= size_; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  double number(double period) {
    static const double kTelling[16] = {0.0,   1.0, -1.0, 0.5,    1e-300,   1e308,     -1e308, 1e-9,
                                        100.0, 1e6, 2.0,  5e-324, INFINITY, -INFINITY, NAN,    0.0};
    const std::uint8_t b = byte();
    if (b < 15) return kTelling[b];
    if (b == 15) return period;
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits = (bits << 8) | byte();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, at_ = 0;
};

// What a play of the input returned: statuses and values, compared bit for bit between plays.
struct Trace {
  std::vector<std::uint64_t> items;
  void add(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    items.push_back(bits);
  }
};

// One FMI call: its status checked, its message when it fails, the status traced.
fmi2Status checked(Trace& trace, fmi2Status s) {
  if (s < fmi2OK || s > fmi2Pending || s == fmi2Fatal) std::abort();
  if (s == fmi2Error && g_messages == 0) std::abort();
  g_messages = 0;
  trace.items.push_back(static_cast<std::uint64_t>(s));
  return s;
}

fmi2Component instantiate(const Fmu& f, std::uint8_t how) {
  g_messages = 0;
  const std::string bad_guid = "{00000000-0000-0000-0000-000000000000}";
  const std::string bad_uri = f.uri + "%zz";
  fmi2Component c = nullptr;
  switch (how % 8) {
    case 5:
      c = fmi2Instantiate("fuzz", fmi2CoSimulation, bad_guid.c_str(), f.uri.c_str(), &kCallbacks,
                          fmi2False, fmi2False);
      break;
    case 6:
      c = fmi2Instantiate("fuzz", fmi2CoSimulation, f.guid.c_str(), bad_uri.c_str(), &kCallbacks,
                          fmi2False, fmi2False);
      break;
    case 7:
      c = fmi2Instantiate("fuzz", fmi2ModelExchange, f.guid.c_str(), f.uri.c_str(), &kCallbacks,
                          fmi2False, fmi2False);
      break;
    default:
      c = fmi2Instantiate(nullptr, fmi2CoSimulation, f.guid.c_str(), f.uri.c_str(), &kCallbacks,
                          fmi2False, how % 2 ? fmi2True : fmi2False);
  }
  if ((c == nullptr) != (how % 8 >= 5)) std::abort();  // refused exactly when it is wrong
  if (c == nullptr && g_messages == 0) std::abort();   // and the master is told why
  g_messages = 0;
  return c;
}

fmi2ValueReference value_reference(Reader& in, const Fmu& f) {
  const std::uint8_t b = in.byte();
  if (b < 224) return static_cast<fmi2ValueReference>(b % f.vars.size());
  return static_cast<fmi2ValueReference>(in.byte()) << 24 | in.byte();
}

// Every Real output after a successful step: finite, and traced.
void outputs(Trace& trace, fmi2Component c, const Fmu& f) {
  for (const hyservo::FmuVariable& v : f.vars) {
    if (v.causality != hyservo::FmuCausality::output || v.boolean) continue;
    double x = 0;
    if (checked(trace, fmi2GetReal(c, &v.value_reference, 1, &x)) != fmi2OK) std::abort();
    if (!std::isfinite(x)) std::abort();
    trace.add(x);
  }
}

void call(Reader& in, Trace& trace, fmi2Component& c, const Fmu& f, long& steps) {
  const double T = f.period_s;
  switch (in.byte() % 14) {
    case 0: {
      const bool stop_defined = in.byte() % 2;
      const double start = in.byte() % 4 ? 0.0 : in.number(T);
      checked(trace, fmi2SetupExperiment(c, fmi2False, 0.0, start, stop_defined, in.number(T)));
      break;
    }
    case 1:
      checked(trace, fmi2EnterInitializationMode(c));
      break;
    case 2:
      checked(trace, fmi2ExitInitializationMode(c));
      break;
    case 3:
    case 4: {  // doStep: mostly at t_k with T_s (a run of them), sometimes off
      const std::uint8_t how = in.byte();
      const int repeat = 1 + how % 16;
      for (int r = 0; r < repeat; ++r) {
        double t = static_cast<double>(steps) * T;
        if (how >= 200) t += (how % 3 == 0 ? 1e-7 : 0.5) * T;
        const double h = how >= 240 ? in.number(T) : T;
        if (checked(trace, fmi2DoStep(c, t, h, fmi2True)) != fmi2OK) break;
        ++steps;
        outputs(trace, c, f);
      }
      break;
    }
    case 5:
    case 6: {  // setReal of up to four values
      const std::size_t n = in.byte() % 5;
      fmi2ValueReference vr[4];
      double v[4];
      for (std::size_t i = 0; i < n; ++i) {
        vr[i] = value_reference(in, f);
        v[i] = in.number(T);
      }
      checked(trace, fmi2SetReal(c, vr, n, v));
      break;
    }
    case 7: {
      const fmi2ValueReference vr = value_reference(in, f);
      double x = 0;
      if (checked(trace, fmi2GetReal(c, &vr, 1, &x)) == fmi2OK) trace.add(x);
      break;
    }
    case 8: {
      const fmi2ValueReference vr = value_reference(in, f);
      fmi2Boolean b = in.byte() % 2;
      if (in.byte() % 2) {
        checked(trace, fmi2SetBoolean(c, &vr, 1, &b));
      } else if (checked(trace, fmi2GetBoolean(c, &vr, 1, &b)) == fmi2OK) {
        trace.add(b);
      }
      break;
    }
    case 9:
      checked(trace, fmi2Terminate(c));
      break;
    case 10:
      if (checked(trace, fmi2Reset(c)) == fmi2OK) steps = 0;
      break;
    case 11: {  // free and instantiate again
      fmi2FreeInstance(c);
      c = instantiate(f, 0);
      steps = 0;
      break;
    }
    case 12: {
      double t = -1;
      if (checked(trace, fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &t)) != fmi2OK ||
          t != static_cast<double>(steps) * T) {
        std::abort();
      }
      break;
    }
    default: {  // what the FMU does not support, or has nothing for
      fmi2FMUstate state = nullptr;
      fmi2ValueReference vr = value_reference(in, f);
      fmi2Integer i = 0;
      checked(trace, fmi2GetFMUstate(c, &state));
      checked(trace, fmi2CancelStep(c));
      checked(trace, fmi2GetInteger(c, &vr, in.byte() % 2, &i));
      checked(trace, fmi2SetDebugLogging(c, in.byte() % 2, 0, nullptr));
    }
  }
}

Trace play(const std::uint8_t* data, std::size_t size) {
  Trace trace;
  Reader in(data, size);
  const Fmu& f = g_fmus[in.byte() % g_fmus.size()];
  fmi2Component c = instantiate(f, in.byte());
  if (c == nullptr) return trace;
  long steps = 0;
  for (int calls = 0; calls < 256 && !in.done(); ++calls) call(in, trace, c, f, steps);
  fmi2FreeInstance(c);
  return trace;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  char dir[] = "/tmp/hyservo-fuzz-fmu-XXXXXX";
  if (::mkdtemp(dir) == nullptr) std::abort();
  g_root = dir;
  std::atexit(remove_root);
  using hyservo::FmuKind;
  for (const char* c : {"srise", "rise", "pid", "rise_aw", "arc", "adrc"}) {
    add_fmu("consistent-case1.toml", {FmuKind::controller, c, false});
  }
  add_fmu("consistent-case1.toml", {FmuKind::controller, "srise", true});
  for (const char* s :
       {"consistent-case1.toml", "consistent-case1-orifice.toml", "single-rod-case1.toml"}) {
    add_fmu(s, {FmuKind::plant, "", false});
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Trace first = play(data, size);
  // The same calls, the same answers: checked on one input in four (by its bytes, so the same
  // inputs every time), since a second play doubles an input's cost.
  std::uint32_t hash = 2166136261U;
  for (std::size_t i = 0; i < size; ++i) hash = (hash ^ data[i]) * 16777619U;
  if (hash % 4 == 0 && play(data, size).items != first.items) std::abort();
  return 0;
}
