// `twin`: the one command-line program wiring the libraries together.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "twin/models/robot.hpp"

int main(int argc, char** argv) {
  twin::models::install_mujoco_handlers();
  CLI::App app{"KR 210 R2700 extra digital twin: recordings, Limiter, planning"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all");
  twin::app::register_record(app);
  twin::app::register_record_grid(app);
  twin::app::register_demo(app);
  twin::app::register_bench(app);
  twin::app::register_model(app);
  twin::app::register_cell(app);
  twin::app::register_learning(app);
  twin::app::register_plan(app);
  twin::app::register_plan_grid(app);
  twin::app::register_rsi_endpoints(app);
  twin::app::register_import(app);
  twin::app::register_render(app);
  twin::app::register_plot(app);
  twin::app::register_tune(app);
  twin::app::register_robustness(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "twin: %s\n", e.what());
    return 2;
  }
  return twin::app::exit_code();
}
