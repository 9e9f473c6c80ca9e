#include "py_vector_controller.hpp"

#include <limits>
#include <optional>

#include "hyservo/core/interrupt.hpp"

namespace py = pybind11;

namespace hyservo::python {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The lanes of one group: one instance of the class for all its runs.
class VectorLanes final : public ControllerLanes {
 public:
  VectorLanes(const py::object& cls, const py::object& gains, std::shared_ptr<FirstError> errors,
              std::size_t n)
      : errors_(std::move(errors)) {
    const py::gil_scoped_acquire gil;  // made with the GIL held, so not in the initialiser list
    // cppcheck-suppress useInitializationList
    call_ = std::make_unique<VectorCall>(cls, gains, n);
  }
  ~VectorLanes() override {
    const py::gil_scoped_acquire gil;
    call_.reset();
  }
  VectorLanes(const VectorLanes&) = delete;
  VectorLanes& operator=(const VectorLanes&) = delete;

  void step(std::span<const Measurement> y, const ReferenceSample& r,
            std::span<double> u_cmd) noexcept override {
    if (failed_ || stop_requested()) {
      std::fill(u_cmd.begin(), u_cmd.end(), kNaN);
      return;
    }
    const py::gil_scoped_acquire gil;
    try {
      call_->step(y, r, u_cmd);
    } catch (...) {
      failed_ = true;
      errors_->keep(std::current_exception());
      std::fill(u_cmd.begin(), u_cmd.end(), kNaN);
    }
  }

 private:
  std::shared_ptr<FirstError> errors_;
  std::unique_ptr<VectorCall> call_;
  bool failed_ = false;
};

// A numpy array of one double per run.
py::array_t<double> per_run(std::size_t n) {
  return py::array_t<double>(static_cast<py::ssize_t>(n));
}
}  // namespace

VectorCall::VectorCall(const py::object& cls, const py::object& gains, std::size_t n)
    : object_(cls()),
      x1_(per_run(n)),
      x2_(per_run(n)),
      x3_(per_run(n)),
      pL_(per_run(n)),
      p1_(per_run(n)),
      p2_(per_run(n)),
      u_applied_(per_run(n)),
      n_(n) {
  if (!gains.is_none()) object_.attr("gains") = gains;
  object_.attr("reset")(n);
  step_ = object_.attr("step");
  y_ = py::module_::import("types").attr("SimpleNamespace")(
      py::arg("x1_m") = x1_, py::arg("x2_m_per_s") = x2_, py::arg("x3_m_per_s2") = x3_,
      py::arg("pL_Pa") = pL_, py::arg("p1_Pa") = p1_, py::arg("p2_Pa") = p2_,
      py::arg("u_applied_V") = u_applied_);
}

void VectorCall::step(std::span<const Measurement> y, const ReferenceSample& r,
                      std::span<double> u_cmd) {
  double* const x1 = x1_.mutable_data();
  double* const x2 = x2_.mutable_data();
  double* const x3 = x3_.mutable_data();
  double* const pL = pL_.mutable_data();
  double* const p1 = p1_.mutable_data();
  double* const p2 = p2_.mutable_data();
  double* const ua = u_applied_.mutable_data();
  for (std::size_t i = 0; i < n_; ++i) {
    x1[i] = y[i].x1_m;
    x2[i] = y[i].x2_m_per_s;
    x3[i] = y[i].x3_m_per_s2;
    pL[i] = y[i].pL_Pa;
    p1[i] = y[i].p1_Pa;
    p2[i] = y[i].p2_Pa;
    ua[i] = y[i].u_applied_V;
  }
  const py::object result = step_(y_, r);
  const auto u = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(result);
  if (!u || static_cast<std::size_t>(u.size()) != n_) {
    throw std::invalid_argument(
        "hyservo.VectorController: step() must return one number per run (" + std::to_string(n_) +
        " here), as a numpy array; it returned " +
        std::string(py::str(py::repr(result))).substr(0, 80));
  }
  const double* const data = u.data();
  for (std::size_t i = 0; i < n_; ++i) u_cmd[i] = data[i];
}

PythonVectorController::PythonVectorController(py::object cls, std::shared_ptr<FirstError> errors,
                                               py::object gains)
    : cls_(std::move(cls)), gains_(std::move(gains)), errors_(std::move(errors)) {
  name_ = py::str(cls_.attr("name"));
}

PythonVectorController::~PythonVectorController() {
  const py::gil_scoped_acquire gil;  // may be destroyed on a study's worker thread
  own_.reset();
  cls_ = py::object();
  gains_ = py::object();
}

void PythonVectorController::reset() noexcept {
  failed_ = false;
  if (!own_) return;
  const py::gil_scoped_acquire gil;
  own_.reset();  // a new instance at the next step: reset(1) on it
}

double PythonVectorController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  if (failed_ || stop_requested()) return kNaN;
  const py::gil_scoped_acquire gil;
  try {
    if (!own_) own_ = std::make_unique<VectorCall>(cls_, gains_, 1);
    double u = kNaN;
    own_->step(std::span<const Measurement>(&y, 1), r, std::span<double>(&u, 1));
    return u;
  } catch (...) {
    failed_ = true;
    errors_->keep(std::current_exception());
  }
  return kNaN;
}

std::unique_ptr<ControllerLanes> PythonVectorController::lanes(
    std::span<Controller* const> group) const {
  try {
    const py::gil_scoped_acquire gil;
    for (Controller* const c : group) {
      const auto* other = dynamic_cast<const PythonVectorController*>(c);
      if (other == nullptr || !other->gains_.equal(gains_)) return nullptr;
    }
    return std::make_unique<VectorLanes>(cls_, gains_, errors_, group.size());
  } catch (...) {  // the class's constructor or reset raised: each run then steps alone
    errors_->keep(std::current_exception());
    return nullptr;
  }
}

}  // namespace hyservo::python
