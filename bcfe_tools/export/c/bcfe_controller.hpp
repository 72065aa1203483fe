// bcfe_controller.hpp -- the bcfe bounded NRIC controller (bcfe_controller.h) as a C++ class
// with the update(q, dq, target) -> tau shape a ros2_control controller's update() or a
// libfranka torque callback calls. Header-only over the C library; no allocation after
// construction, no exceptions after construction (update returns a code).
//
//   bcfe::Controller ctrl(bcfe_indy7_params, BCFE_INDY7_PARAMS_LENGTH);   // or a std::vector<double>
//   ctrl.reset(q);                                   // at the measured pose, before the first update
//   const double* tau = ctrl.update(q, dq, target);  // every tick: joint torques [N m], n values
//   if (ctrl.fault()) { ... }                        // latched: tau holds sat(g(q_good)) until reset
//
// Units: SI (rad, rad/s, m, N m); arrays in the model's joint order; matrices row-major.
#ifndef BCFE_CONTROLLER_HPP
#define BCFE_CONTROLLER_HPP

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "bcfe_controller.h"

namespace bcfe {

using TaskTarget = bcfe_task_target;    // p [m], R (row-major), v [m/s, rad/s], a [m/s^2, rad/s^2]
using JointTarget = bcfe_joint_target;  // q [rad], dq [rad/s], ddq [rad/s^2]
using RigidTerms = bcfe_rigid;          // M, b, J, Jdq, p, R from the caller's dynamics library

class Controller {
public:
    // Load a parameter block (bcfe_params_<robot>.h, .bin, or the YAML's parameter_block).
    // Throws std::invalid_argument naming the rejected entry.
    Controller(const double* block, std::size_t length) { load(block, length); }
    explicit Controller(const std::vector<double>& block) { load(block.data(), block.size()); }

    // Start at the measured state (dq nullptr: at rest). Throws std::runtime_error when the
    // state is not finite or the sampled loop of eq. (3) would be unstable at this pose.
    void reset(const double* q, const double* dq = nullptr) {
        const int code = bcfe_ctrl_reset(&ctrl_, q, dq);
        if (code != BCFE_OK) throw std::runtime_error(std::string("bcfe reset: ") + bcfe_strerror(code));
        t_ = 0.0;
        code_ = BCFE_OK;
    }

    // One tick at time t [s] (or the internal clock k dt); returns tau [N m] (n values, valid
    // until the next call). The rigid-body terms come from the block's model, or from `rigid`
    // evaluated at dynamics_state() when given.
    const double* update(const double* q, const double* dq, const TaskTarget& target, const RigidTerms* rigid = nullptr) {
        return update(t_, q, dq, target, rigid);
    }
    const double* update(const double* q, const double* dq, const JointTarget& target, const RigidTerms* rigid = nullptr) {
        return update(t_, q, dq, target, rigid);
    }
    const double* update(double t, const double* q, const double* dq, const TaskTarget& target,
                         const RigidTerms* rigid = nullptr) {
        code_ = rigid ? bcfe_ctrl_step_task(&ctrl_, rigid, t, q, dq, &target, tau_)
                      : bcfe_ctrl_step_task_model(&ctrl_, t, q, dq, &target, tau_);
        t_ = t + ctrl_.p.dt;
        return tau_;
    }
    const double* update(double t, const double* q, const double* dq, const JointTarget& target,
                         const RigidTerms* rigid = nullptr) {
        code_ = rigid ? bcfe_ctrl_step_joint(&ctrl_, rigid, t, q, dq, &target, tau_)
                      : bcfe_ctrl_step_joint_model(&ctrl_, t, q, dq, &target, tau_);
        t_ = t + ctrl_.p.dt;
        return tau_;
    }

    // Where the caller evaluates its rigid-body terms for the next update: (q_n, dq_n).
    void dynamics_state(const double* q, const double* dq, const double** q_state, const double** dq_state) const {
        bcfe_ctrl_dynamics_state(&ctrl_, q, dq, q_state, dq_state);
    }

    // The feed-forward at the measured motor temperatures [deg C] (nullptr: at t_ref); every ~0.1 s.
    void set_temperature(const double* temp) { bcfe_ctrl_set_temperature(&ctrl_, temp); }

    int joints() const { return ctrl_.p.n; }
    double dt() const { return ctrl_.p.dt; }
    bool fault() const { return ctrl_.fault != 0; }
    int code() const { return code_; }  // the last update's code (BCFE_OK, 1..5 latched now, BCFE_HOLD, < 0 misuse)
    const char* reason() const { return bcfe_strerror(fault() ? ctrl_.fault_code : code_); }
    const double* signal(int which) const { return bcfe_ctrl_signal(&ctrl_, which); }  // BCFE_SIG_*
    const bcfe_ctrl& c() const { return ctrl_; }

private:
    void load(const double* block, std::size_t length) {
        bcfe_params p;
        std::size_t bad = 0;
        if (bcfe_params_load(&p, block, length, &bad) != BCFE_OK)
            throw std::invalid_argument("bcfe: parameter block rejected at entry " + std::to_string(bad));
        if (bcfe_ctrl_init(&ctrl_, &p) != BCFE_OK) throw std::invalid_argument("bcfe: init failed");
        for (double& x : tau_) x = 0.0;
    }

    bcfe_ctrl ctrl_;
    double tau_[BCFE_MAX_JOINTS];
    double t_ = 0.0;
    int code_ = BCFE_OK;
};

}  // namespace bcfe

#endif  // BCFE_CONTROLLER_HPP
