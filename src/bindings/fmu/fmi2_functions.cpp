// The FMI 2.0 co-simulation entry points of the hyservo FMU (docs/fmu.md). Each forwards to its
// Instance; no exception leaves a function, and a call the FMU does not support (model exchange,
// FMU state, derivatives, asynchronous steps) is logged and returns fmi2Error.
#include <cstring>
#include <exception>
#include <string>

#include "fmi2.h"
#include "instance.hpp"

#define HYSERVO_FMI2_EXPORT extern "C" __attribute__((visibility("default")))

namespace {

using hyservo::fmu::Instance;

Instance* as_instance(fmi2Component c) {
  return static_cast<Instance*>(c);
}

// The resource folder from the URI the importer gives: file:///abs/path or file:/abs/path,
// percent-escapes decoded.
std::string resource_path(fmi2String uri) {
  if (!uri) throw std::runtime_error("no fmuResourceLocation given");
  std::string s(uri);
  if (s.rfind("file://", 0) == 0) {
    s = s.substr(7);
  } else if (s.rfind("file:", 0) == 0) {
    s = s.substr(5);
  } else {
    throw std::runtime_error("fmuResourceLocation '" + s + "' is not a file: URI");
  }
  if (s.rfind("localhost/", 0) == 0) s = s.substr(9);
  auto hex = [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
  };
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    if (i + 2 >= s.size() || !hex(s[i + 1]) || !hex(s[i + 2])) {
      throw std::runtime_error("fmuResourceLocation '" + std::string(uri) +
                               "': a percent-escape '" + s.substr(i, 3) +
                               "' that is not % and two hexadecimal digits");
    }
    out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
    i += 2;
  }
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  return out;
}

template <class Body>
fmi2Status guarded(fmi2Component c, const char* call, Body body) noexcept {
  if (!c) return fmi2Error;
  try {
    return body(*as_instance(c));
  } catch (const std::exception& e) {
    try {
      return as_instance(c)->error(std::string(call) + ": " + e.what());
    } catch (...) {
      return fmi2Fatal;
    }
  } catch (...) {
    return fmi2Fatal;
  }
}

fmi2Status unsupported(fmi2Component c, const char* call) noexcept {
  return guarded(c, call, [&](Instance& i) {
    return i.error(std::string(call) + " is not supported by this FMU");
  });
}

}  // namespace

HYSERVO_FMI2_EXPORT const char* fmi2GetTypesPlatform() {
  return "default";
}
HYSERVO_FMI2_EXPORT const char* fmi2GetVersion() {
  return "2.0";
}

HYSERVO_FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                                  fmi2String guid, fmi2String resourceLocation,
                                                  const fmi2CallbackFunctions* functions,
                                                  fmi2Boolean /*visible*/, fmi2Boolean loggingOn) {
  const char* name = instanceName ? instanceName : "hyservo";
  auto log = [&](const std::string& message) {
    if (functions && functions->logger) {
      functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError", "%s",
                        message.c_str());
    }
  };
  if (fmuType != fmi2CoSimulation) {
    log("fmi2Instantiate: this FMU is for co-simulation only");
    return nullptr;
  }
  try {
    return new Instance(name, resource_path(resourceLocation), guid ? guid : "", functions,
                        loggingOn != fmi2False);
  } catch (const std::exception& e) {
    log(std::string("fmi2Instantiate: ") + e.what());
    return nullptr;
  }
}

HYSERVO_FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
  delete as_instance(c);
}

HYSERVO_FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t,
                                                   const fmi2String[]) {
  return guarded(c, "fmi2SetDebugLogging", [&](Instance& i) {
    i.set_logging(loggingOn != fmi2False);
    return fmi2OK;
  });
}

HYSERVO_FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real,
                                                   fmi2Real startTime, fmi2Boolean stopTimeDefined,
                                                   fmi2Real stopTime) {
  return guarded(c, "fmi2SetupExperiment", [&](Instance& i) {
    return i.setup(startTime, stopTimeDefined != fmi2False, stopTime);
  });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  return guarded(c, "fmi2EnterInitializationMode",
                 [](Instance& i) { return i.enter_initialization(); });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return guarded(c, "fmi2ExitInitializationMode",
                 [](Instance& i) { return i.exit_initialization(); });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
  return guarded(c, "fmi2Terminate", [](Instance& i) { return i.terminate(); });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
  return guarded(c, "fmi2Reset", [](Instance& i) { return i.reset(); });
}

HYSERVO_FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                           fmi2Real value[]) {
  return guarded(c, "fmi2GetReal", [&](Instance& i) { return i.get_real(vr, n, value); });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                           const fmi2Real value[]) {
  return guarded(c, "fmi2SetReal", [&](Instance& i) { return i.set_real(vr, n, value); });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, fmi2Boolean value[]) {
  return guarded(c, "fmi2GetBoolean", [&](Instance& i) { return i.get_boolean(vr, n, value); });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Boolean value[]) {
  return guarded(c, "fmi2SetBoolean", [&](Instance& i) { return i.set_boolean(vr, n, value); });
}
// No Integer or String variables: any value reference is wrong (an empty call is fine).
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference[], size_t n,
                                              fmi2Integer[]) {
  return n == 0 ? fmi2OK : unsupported(c, "fmi2GetInteger (the FMU has no Integer variables)");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference[], size_t n,
                                              const fmi2Integer[]) {
  return n == 0 ? fmi2OK : unsupported(c, "fmi2SetInteger (the FMU has no Integer variables)");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], size_t n,
                                             fmi2String[]) {
  return n == 0 ? fmi2OK : unsupported(c, "fmi2GetString (the FMU has no String variables)");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], size_t n,
                                             const fmi2String[]) {
  return n == 0 ? fmi2OK : unsupported(c, "fmi2SetString (the FMU has no String variables)");
}

HYSERVO_FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                          fmi2Real communicationStepSize, fmi2Boolean) {
  return guarded(c, "fmi2DoStep", [&](Instance& i) {
    return i.do_step(currentCommunicationPoint, communicationStepSize);
  });
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
  return unsupported(c, "fmi2CancelStep");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind, fmi2Status*) {
  return unsupported(c, "fmi2GetStatus");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                                                 fmi2Real* value) {
  if (s == fmi2LastSuccessfulTime && c && value) {
    *value = as_instance(c)->last_time();
    return fmi2OK;
  }
  return unsupported(c, "fmi2GetRealStatus (but for fmi2LastSuccessfulTime)");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind,
                                                    fmi2Integer*) {
  return unsupported(c, "fmi2GetIntegerStatus");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                                    fmi2Boolean* value) {
  if (s == fmi2Terminated && c && value) {
    *value = fmi2False;
    return fmi2OK;
  }
  return unsupported(c, "fmi2GetBooleanStatus (but for fmi2Terminated)");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind,
                                                   fmi2String*) {
  return unsupported(c, "fmi2GetStringStatus");
}

HYSERVO_FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate*) {
  return unsupported(c, "fmi2GetFMUstate");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate) {
  return unsupported(c, "fmi2SetFMUstate");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate*) {
  return unsupported(c, "fmi2FreeFMUstate");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, size_t*) {
  return unsupported(c, "fmi2SerializedFMUstateSize");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[],
                                                     size_t) {
  return unsupported(c, "fmi2SerializeFMUstate");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], size_t,
                                                       fmi2FMUstate*) {
  return unsupported(c, "fmi2DeSerializeFMUstate");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                            const fmi2ValueReference[], size_t,
                                                            const fmi2ValueReference[], size_t,
                                                            const fmi2Real[], fmi2Real[]) {
  return unsupported(c, "fmi2GetDirectionalDerivative");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c,
                                                           const fmi2ValueReference[], size_t,
                                                           const fmi2Integer[], const fmi2Real[]) {
  return unsupported(c, "fmi2SetRealInputDerivatives");
}
HYSERVO_FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                                            const fmi2ValueReference[], size_t,
                                                            const fmi2Integer[], fmi2Real[]) {
  return unsupported(c, "fmi2GetRealOutputDerivatives");
}
