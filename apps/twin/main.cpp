// `twin`: the one command-line program wiring the libraries together.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "twin/core/spelling.hpp"
#include "twin/models/robot.hpp"

namespace twin::app {
namespace {
// What a command reports back to main, and how errors are shown.
int g_exit_code = 0;
bool g_json_errors = false;
std::string g_command_line;
}  // namespace

int exit_code() { return g_exit_code; }
void set_exit_code(int code) { g_exit_code = code; }
void set_json_errors(bool on) { g_json_errors = on; }
void set_command_line(int argc, char** argv) {
  g_command_line = "twin";
  for (int i = 1; i < argc; ++i) g_command_line += std::string(" ") + argv[i];
}
const std::string& command_line() { return g_command_line; }
void report_error(const std::string& command, const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", command.c_str(), message.c_str());
  if (g_json_errors) std::cout << nlohmann::json{{"command", command}, {"error", message}}.dump() << std::endl;
}

}  // namespace twin::app

namespace {

using twin::core::suggestion;

// The command the user named (the deepest one parsed), or the program itself.
const CLI::App* named_command(const CLI::App& app) {
  const CLI::App* at = &app;
  for (bool deeper = true; deeper;) {
    deeper = false;
    for (const CLI::App* sub : at->get_subcommands()) at = sub, deeper = true;
  }
  return at;
}

// A parse error in one line, naming what was wrong and, for a misspelled option
// or command, the nearest right one.
int report_parse_error(const CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
  const CLI::App* command = named_command(app);
  const std::string who = command == &app ? "twin" : "twin " + command->get_name();
  std::string text = e.what();
  if (dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr) {
    std::vector<std::string> names;
    for (const CLI::Option* option : command->get_options())
      for (const std::string& name : option->get_lnames()) names.push_back("--" + name);
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg.rfind("--", 0) != 0) continue;
      const std::string name = arg.substr(0, arg.find('='));
      if (std::find(names.begin(), names.end(), name) != names.end()) continue;
      // An option of other commands: say which, rather than suggest a lookalike.
      std::string takers;
      for (const CLI::App* other : app.get_subcommands({}))
        for (const CLI::Option* option : other->get_options())
          for (const std::string& long_name : option->get_lnames())
            if ("--" + long_name == name && takers.find(" " + other->get_name() + ",") == std::string::npos)
              takers += " " + other->get_name() + ",";
      if (!takers.empty()) takers.pop_back();
      text = takers.empty() ? "unknown option " + name + suggestion(name, names)
                            : name + " does not act here: it is an option of" + takers;
      break;
    }
  }
  if (command == &app && dynamic_cast<const CLI::RequiredError*>(&e) != nullptr && app.get_subcommands().empty())
    text = "a command is required; twin --help lists them";
  twin::app::report_error(who, text);
  return e.get_exit_code();
}

}  // namespace

int main(int argc, char** argv) {
  twin::models::install_mujoco_handlers();
  CLI::App app{"KR 210 R2700 extra digital twin: recordings, Limiter, planning"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all");
  app.set_version_flag("--version", std::string("twin ") + TWIN_VERSION);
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
  twin::app::set_command_line(argc, argv);
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--json") twin::app::set_json_errors(true);
  // A first word that is no command: say so (CLI11 says "A subcommand is required").
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> commands;
    for (const CLI::App* sub : app.get_subcommands({})) commands.push_back(sub->get_name());
    if (std::find(commands.begin(), commands.end(), argv[1]) == commands.end()) {
      twin::app::report_error("twin", "unknown command \"" + std::string(argv[1]) + "\"" +
                                          suggestion(argv[1], commands) + "; twin --help lists them");
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return report_parse_error(app, e, argc, argv);
  } catch (const std::exception& e) {
    twin::app::report_error("twin", e.what());
    return 2;
  }
  return twin::app::exit_code();
}
