// SPDX-License-Identifier: MIT
// The complete stepping controller on a scripted measurement sequence: prints the phase
// timeline (every switch, with the reason, the CoP reference and the torques).
//
// The "plant" is scripted (examples/scripted_plant.hpp): the measured CoP follows the
// controller's reference and the swing foot lands 1.2 s after lift-off. It shows the state
// machine and the interface; the Box2D example (poise-lateral-stepping) shows real balance.
#include <poise/poise.hpp>

#include "scripted_plant.hpp"

#include <cstdio>

namespace {
const char* reason(poise::Transition t) {
  switch (t) {
    case poise::Transition::start_stepping: return "start_time elapsed";
    case poise::Transition::cop_threshold: return "CoP passed the threshold";
    case poise::Transition::touchdown: return "swing foot touched down";
    case poise::Transition::hold_elapsed: return "touchdown hold elapsed";
    case poise::Transition::steps_done: return "all steps taken";
    case poise::Transition::safety: return "safety guard";
    case poise::Transition::timeout: return "single-support timeout";
    case poise::Transition::none: break;
  }
  return "";
}
}  // namespace

int main() {
  // Configuration: defaults (units in lateral_stepping_controller.hpp), 4 steps.
  poise::LateralSteppingConfig<double> config;
  config.phases.steps = 4;
  poise::LateralSteppingController<double> controller(config);
  if (!controller.valid()) {
    std::printf("invalid configuration:\n%s", controller.validation().to_string().c_str());
    return 2;
  }
  poise_examples::ScriptedPlant<double> plant(config);

  std::printf("%8s  %-15s %-28s %9s %8s   %s\n", "t [s]", "phase", "because", "P_d [mm]",
              "steps", "tau RA RH LH LA [N m]");
  poise::SteppingCommand<double> command;
  for (int tick = 0; tick < 25000; ++tick) {  // 25 s at 1 kHz
    const auto measurement = plant.measure(command, 0.001);
    command = controller.update(measurement);
    if (command.transition != poise::Transition::none) {
      std::printf("%8.3f  %-15s %-28s %9.1f %8d   %6.2f %6.2f %6.2f %6.2f\n", command.time,
                  poise::phase_name(command.phase), reason(command.transition),
                  1000.0 * command.cop_ref, command.steps_completed, command.tau(0),
                  command.tau(1), command.tau(2), command.tau(3));
    }
  }
  std::printf("final phase: %s after %d steps\n", poise::phase_name(command.phase),
              command.steps_completed);
  return command.steps_completed == 4 && command.phase == poise::Phase::balance ? 0 : 1;
}
