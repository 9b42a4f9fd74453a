// The RSI endpoints set up on the twin, as `twin serve` and `twin drive` run them:
// what the program takes from the command line is the options alone.
#pragma once

#include <string>

#include "twin/closed_loop/fake_robot.hpp"
#include "twin/closed_loop/sensor_client.hpp"

namespace twin::closed_loop {

// `twin drive` on the twin: each motion planned on the twin's own PTP
// (twin_motion), the client's options checked, and the learned models of the
// axes the motion (or the program in `program_file`, when given) moves required.
// A program also takes the controller's own run of it as the yardstick of its
// time ratio. Throws naming the option, file or field.
// With `stream_file` (--target-stream), a target that moves: the client follows
// the stream's target as a sensor would give it (follow), from --start-pose.
void drive_on_twin(app::DriveOptions* drive, const std::string& program_file, const std::string& stream_file = "");

}  // namespace twin::closed_loop
