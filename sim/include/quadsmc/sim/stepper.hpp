#pragma once
/// The plant's side of a run, one loop for every way of running it: the tick order, the
/// schedule and swap requests, arbitration and failover (plant::StepProtocol, which owns the
/// Arbiter), the held inputs and the model step. What it exchanges with the other roles goes
/// through a PlantTransport with two implementations:
///  - in process (sim/in_process.hpp): guidance, the hot controllers, the disturbance and the
///    monitor are stepped in this process when PlantState(k) is published (quadsmc sim);
///  - DDS (the quadsmc-plant node): PlantState(k) is written, the inputs are taken from the
///    readers, validated, and waited for.
/// `quadsmc sim` and `quadsmc launch` therefore run the same decisions in the same order: a
/// lockstep distributed run reproduces the in-process trace by construction.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/plant/step_protocol.hpp"
#include "quadsmc/sim/uncertainty.hpp"

namespace quadsmc::sim {

/// The inputs of the steps the plant has not integrated yet, as they arrive: Disturbance(j) and
/// each running variant's Command(j), valid or invalid, for j in [first, first + horizon).
/// Fixed storage sized at construction, so storing and finding inputs allocates nothing (an
/// invalid command's reason is the exception).
class Inbox {
 public:
  Inbox(std::vector<std::int32_t> variants, Tick horizon);
  /// Steps before k are done: their inputs are dropped.
  void Advance(Tick k);
  [[nodiscard]] Tick first() const { return first_; }
  [[nodiscard]] Tick horizon() const { return static_cast<Tick>(slots_.size()); }
  /// Each returns false (and stores nothing) for a step outside [first, first + horizon) or a
  /// variant that is not running. A variant's valid command wins over an invalid one.
  bool AddCommand(std::int32_t variant, const Command& c);
  bool AddInvalid(std::int32_t variant, Tick tick, const std::string& why);
  /// A valid command of a step already integrated (a standby that lags, e.g. one that just
  /// joined and works off its backlog): stored nowhere, but it counts for last_command_tick.
  void NoteLate(std::int32_t variant, Tick tick);
  bool AddDisturbance(const DisturbanceSample& d);  // the first one of a step is kept
  [[nodiscard]] bool HasDisturbance(Tick k) const;
  [[nodiscard]] const DisturbanceSample* DisturbanceAt(Tick k) const;  // null if none
  /// The variants that answered step k, with a valid or an invalid command.
  [[nodiscard]] const plant::AnswerSet& Answered(Tick k) const;
  [[nodiscard]] const Command* CommandOf(Tick k, std::int32_t variant) const;  // valid only
  [[nodiscard]] const std::string& WhyInvalid(Tick k, std::int32_t variant) const;
  /// The last step each variant delivered a valid command for, for the variants that delivered
  /// one (swap requests' liveness check; built on call, as requests are rare).
  [[nodiscard]] std::map<std::int32_t, Tick> last_command_tick() const;

 private:
  struct Answer {
    bool valid{false};
    bool invalid{false};
    Command command;
    std::string why;
  };
  struct Slot {
    Tick tick{-1};
    bool has_disturbance{false};
    DisturbanceSample disturbance;
    plant::AnswerSet answered;
    std::vector<Answer> answers;  // one per running variant
  };
  Slot* SlotFor(Tick tick);  // reset for `tick` on first use; null outside the window
  [[nodiscard]] const Slot* Find(Tick tick) const;
  [[nodiscard]] int IndexOf(std::int32_t variant) const;

  std::vector<std::int32_t> variants_;
  std::vector<Slot> slots_;
  Tick first_{0};
  std::vector<Tick> last_;  // per running variant; -1: none yet
  plant::AnswerSet none_;
  std::string no_reason_;
};

/// A swap request as the plant receives it.
struct SwapRequestIn {
  std::int64_t request_id{-1};
  std::int32_t variant{-1};
  Tick at_step{-1};
};

/// What the stepper exchanges with the rest of the run, and the clock it runs on.
class PlantTransport {
 public:
  virtual ~PlantTransport() = default;
  /// Wall seconds on the run's clock (in process: always 0, there is no clock).
  virtual double Now() = 0;
  /// Real time: returns at wall time `t_s` on that clock (in process: never called).
  virtual void SleepUntil(double t_s) = 0;
  /// PlantState(k) goes out, with the variant step k will apply (`active`) and the command step
  /// k-1 applied.
  virtual void Publish(Tick k, const PlantState& state, std::int32_t active,
                       const AppliedCommand& applied_prev) = 0;
  /// Swap requests that arrived since the last call, appended to *out.
  virtual void TakeSwapRequests(std::vector<SwapRequestIn>* out) = 0;
  /// A swap took effect (planned, requested or a failover; `what` says which), or a request was
  /// refused (ok false, `reason` says why).
  virtual void Announce(const plant::SwapEvent& e, bool ok, const std::string& what) = 0;
  /// Takes the inputs that arrived into the inbox.
  virtual void Poll(Inbox* inbox) = 0;
  /// Step k still lacks inputs: waits about `max_s` of wall time for more; may throw to stop the
  /// run (shutdown requested).
  virtual void Wait(Tick k, double max_s) = 0;
  /// Lockstep: wall seconds since the freshest heartbeat of a process running `variant`.
  virtual double HeartbeatAge(std::int32_t variant) = 0;
  /// Step k has been waited for `waited_s` (lacking Disturbance(k) if `need_disturbance`, else
  /// the active's Command(k)); called on every wait.
  virtual void Waiting(Tick k, bool need_disturbance, double waited_s, std::int64_t misses) = 0;
  /// Step k is integrated (the plant is at step k + 1).
  virtual void Stepped(Tick k, std::int64_t misses) = 0;
  /// Who holds step k, for the stall message: "guidance (...)".
  virtual std::string Culprit(Tick k, const Inbox& inbox) = 0;
  /// The run stops at step k for `reason` (`stalled`: the watchdog fired); the stepper then
  /// throws std::runtime_error(reason + the returned context).
  virtual std::string Failing(Tick k, const std::string& reason, bool stalled) = 0;
};

struct StepperConfig {
  plant::StepProtocolConfig protocol;
  plant::ArbiterConfig arbiter;
  std::vector<std::int32_t> variants;  // running controllers' ids (the arbiter's priority)
  std::vector<std::string> names;      // the same, by name (messages)
  Tick last{0};                        // the last step published
  double dt{0.001};
  Tick horizon{3};                     // inbox window: commands up to k+2, disturbances k+window+1
  std::function<std::string(Tick)> time_of;  // "t = ..." text of a step, for messages
  config::ActuatorBlock actuator;      // uncertainty.actuator: limits and lags of the applied command
};

/// The stepper of scenario `sc`; `realtime` selects the protocol (the in-process run is lockstep).
StepperConfig StepperConfigOf(const config::Scenario& sc, bool realtime);

class PlantStepper {
 public:
  PlantStepper(const plant::Plant& model, StepperConfig config);
  /// Steps 0 .. last from `initial` (PlantState(last) is published, not integrated). Throws
  /// std::runtime_error naming the step when the run stops (stalled, invalid commands, or the
  /// transport's Wait throwing).
  void Run(const PlantState& initial, PlantTransport* transport);
  /// Run, one phase at a time, for a process that steps many vehicles in one loop (a fleet's
  /// plant, docs/fleet.md): Start once; then per step Begin (PlantState(k) out; false once the
  /// last step is published: the run is done) and TryIntegrate until it returns true (it polls
  /// the transport and decides; false: step k still waits, the caller waits for inputs). Run is
  /// exactly Start, then Begin and TryIntegrate with the transport's Wait between tries.
  void Start(const PlantState& initial, PlantTransport* transport);
  bool Begin();
  bool TryIntegrate();
  /// The step being run (Begin published it; TryIntegrate integrates it).
  [[nodiscard]] Tick step() const { return k_; }
  /// Called after each integrated step k (the allocation test counts around it).
  void set_on_step(std::function<void(Tick)> f) { on_step_ = std::move(f); }
  [[nodiscard]] std::int64_t misses() const { return protocol_.misses(); }
  [[nodiscard]] const PlantState& state() const { return state_; }
  /// Where the transport takes the inputs (also before Run: what arrives early is kept).
  [[nodiscard]] Inbox* inbox() { return &inbox_; }

 private:
  const plant::Plant& model_;
  StepperConfig config_;
  plant::StepProtocol protocol_;
  Inbox inbox_;
  Actuator actuator_;
  PlantState state_;
  PlantTransport* tr_{nullptr};
  Tick k_{0};
  AppliedCommand applied_;
  DisturbanceSample held_disturbance_;
  double wait_start_{0};
  [[noreturn]] void Fail(const std::string& reason, bool stalled);
  std::vector<SwapRequestIn> requests_;
  std::function<void(Tick)> on_step_;
};

}  // namespace quadsmc::sim
