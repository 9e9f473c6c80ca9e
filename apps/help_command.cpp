// What happens before and around CLI11's parse so that the command line helps as git and cargo
// do: bare `hyservo` and `hyservo help [COMMAND]` print the help, a first word that is no command
// and an option a command does not have get "did you mean" (nearest_name, the suggestion the
// scenario keys get).
#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/core/fields.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {
namespace {

std::vector<std::string> command_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    names.push_back(sub->get_name());
  }
  return names;
}

std::string suggestion(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string near = nearest_name(word, candidates);
  return near.empty() ? std::string() : "; did you mean '" + near + "'?";
}

}  // namespace

std::optional<int> help_or_unknown_command(CLI::App& app, int argc, char** argv) {
  if (argc < 2) {  // bare `hyservo`: what it can do (and exit 2: no command was given)
    std::cout << app.help();
    return kExitBadInput;
  }
  const std::string first = argv[1];
  const std::vector<std::string> commands = command_names(app);
  if (first == "help") {
    if (argc == 2) {
      std::cout << app.help();
      return kExitOk;
    }
    const std::string topic = argv[2];
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (sub->get_name() == topic) {
        std::cout << sub->help(app.get_name());
        return kExitOk;
      }
    }
    std::cerr << "hyservo help: no command '" << topic << "'" << suggestion(topic, commands)
              << " (hyservo help lists them)\n";
    return kExitBadInput;
  }
  if (first.empty() || first[0] == '-') return std::nullopt;  // --help, --version: CLI11's
  for (const std::string& c : commands) {
    if (c == first) return std::nullopt;
  }
  std::cerr << "hyservo: no command '" << first << "'" << suggestion(first, commands)
            << " (hyservo help lists them)\n";
  return kExitBadInput;
}

int parse_failure(CLI::App& app, const CLI::ParseError& e) {
  // A word the command did not take (an option it does not have is likelier the mistake than
  // what CLI11 reports first, such as a missing scenario): named, with the nearest option.
  const std::vector<CLI::App*> parsed = app.get_subcommands();
  const std::vector<std::string> left =
      parsed.size() == 1 ? parsed.front()->remaining() : std::vector<std::string>();
  if (left.empty() ||
      (left.front().rfind("--", 0) != 0 && dynamic_cast<const CLI::ExtrasError*>(&e) == nullptr)) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  const CLI::App& command = *parsed.front();
  std::cerr << "hyservo " << command.get_name() << ": ";
  const std::string& word = left.front();
  if (word.rfind("--", 0) == 0) {
    std::vector<std::string> options;
    for (const CLI::Option* o : command.get_options()) {
      for (const std::string& name : o->get_lnames()) options.push_back("--" + name);
    }
    const std::string option = word.substr(0, word.find('='));
    std::cerr << "no option '" << option << "'" << suggestion(option, options);
  } else {
    std::cerr << "an argument not expected: '" << word << "'";
  }
  std::cerr << " (hyservo help " << command.get_name() << " lists its options)\n";
  return kExitBadInput;
}

}  // namespace hyservo::cli
