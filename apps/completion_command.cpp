// What is generated from the command line's own definition (the CLI11 app): the bash and zsh
// completion scripts (`hyservo completion bash|zsh`), the man page (`hyservo manpage`), and the
// examples that end each command's --help. Nothing here lists a command or an option by hand
// except the examples.
#include <CLI/CLI.hpp>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "hyservo/core/version.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {
namespace {

std::vector<const CLI::App*> commands_of(const CLI::App& app) {
  return app.get_subcommands([](const CLI::App*) { return true; });
}

// A command's option names as typed (--controller, -h, --help).
std::vector<std::string> option_names(const CLI::App& command) {
  std::vector<std::string> names;
  for (const CLI::Option* o : command.get_options()) {
    for (const std::string& s : o->get_snames()) names.push_back("-" + s);
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
  }
  return names;
}

std::string joined(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : " ") + w;
  return out;
}

// The examples at the end of each command's --help: the commands a new user reaches for first.
const std::map<std::string, std::vector<std::string>>& examples() {
  static const std::map<std::string, std::vector<std::string>> table = {
      {"run",
       {"hyservo run scenarios/consistent-case1.toml --controller srise,rise --out results/c1",
        "hyservo run --set plant.mass_kg=36 --every 10",
        "hyservo run robust-case1.toml --sample 7"}},
      {"check", {"hyservo check scenarios/paper-case1.toml", "hyservo check --json"}},
      {"batch",
       {"hyservo batch --grid simulation.u_sat_V=0.4:0.8:5 --grid controllers.srise.gamma1=0.2,0.3 "
        "--out sweep.csv"}},
      {"montecarlo",
       {"hyservo montecarlo scenarios/robust-case1.toml --samples 1000 --out results/mc",
        "hyservo montecarlo scenarios/robust-case1.toml --shard 1/4 --out part1"}},
      {"tune", {"hyservo tune scenarios/robust-case1.toml --controller pid --samples 16"}},
      {"benchmark",
       {"hyservo benchmark scenarios/benchmark.toml",
        "hyservo benchmark scenarios/benchmark.toml --plugin ./libmine.so --controller mine"}},
      {"freqresp", {"hyservo freqresp --controller pid,srise --from-Hz 1 --to-Hz 200"}},
      {"excite",
       {"hyservo excite --signal prbs --amplitude-V 0.05 --out u.csv",
        "hyservo excite scenarios/robust-case1.toml --respond --out log.csv"}},
      {"identify",
       {"hyservo identify log.csv --scenario scenarios/robust-case1.toml --out results/id",
        "hyservo identify log.csv --model orifice --fit mass_kg,flow_gain_m3_per_s_V"}},
      {"export-fmu",
       {"hyservo export-fmu --controller srise --out fmus", "hyservo export-fmu --plant"}},
      {"plot", {"hyservo plot results/c1", "hyservo plot --compare cmp results/mc1 results/mc2"}},
      {"completion",
       {"source <(hyservo completion bash)", "hyservo completion zsh > ~/.zfunc/_hyservo"}},
  };
  return table;
}

// roff text: backslashes escaped, hyphens of options unbreakable, a leading dot or quote guarded.
std::string roff(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '\\') {
      out += "\\e";
    } else if (c == '-') {
      out += "\\-";
    } else {
      out += c;
    }
  }
  if (!out.empty() && (out[0] == '.' || out[0] == '\'')) out.insert(0, "\\&");
  return out;
}

// "hyservo: simulate …" → "simulate …".
std::string without_name(const std::string& description) {
  const std::string prefix = "hyservo: ";
  return description.rfind(prefix, 0) == 0 ? description.substr(prefix.size()) : description;
}

void man_command(std::ostringstream& os, const CLI::App& c) {
  os << ".SS \"hyservo " << roff(c.get_name()) << "\"\n" << roff(c.get_description()) << "\n";
  for (const CLI::Option* o : c.get_options()) {
    std::string name = o->get_name(false, true);
    if (o->get_positional()) name = o->get_name();
    os << ".TP\n.B " << roff(name);
    if (o->get_expected_min() > 0 && !o->get_positional())
      os << " \\fI" << o->get_type_name() << "\\fR";
    os << "\n"
       << roff(o->get_description().empty() ? "(no description)" : o->get_description()) << "\n";
  }
  const auto e = examples().find(c.get_name());
  if (e == examples().end()) return;
  os << ".PP\nExamples:\n.RS\n";
  for (const std::string& line : e->second) os << ".nf\n" << roff(line) << "\n.fi\n";
  os << ".RE\n";
}

}  // namespace

void add_examples(CLI::App& app) {
  for (CLI::App* c : app.get_subcommands([](CLI::App*) { return true; })) {
    const auto e = examples().find(c->get_name());
    if (e == examples().end()) continue;
    std::string footer = "\nExamples:\n";
    for (const std::string& line : e->second) footer += "  " + line + "\n";
    c->footer(footer);
  }
}

std::string bash_completion(const CLI::App& app) {
  std::ostringstream os;
  os << "# bash completion for hyservo, generated by `hyservo completion bash` from its command "
        "line\n"
     << "_hyservo() {\n"
     << "  local cur=\"${COMP_WORDS[COMP_CWORD]}\" cmd=\"${COMP_WORDS[1]}\" words=\n"
     << "  if [ \"$COMP_CWORD\" -eq 1 ]; then\n"
     << "    words=\"" << joined([&] {
          std::vector<std::string> names{"help"};
          for (const CLI::App* c : commands_of(app)) names.push_back(c->get_name());
          return names;
        }())
     << " --help --version\"\n"
     << "  else\n    case \"$cmd\" in\n";
  for (const CLI::App* c : commands_of(app)) {
    os << "      " << c->get_name() << ") words=\"" << joined(option_names(*c)) << "\" ;;\n";
  }
  os << "    esac\n  fi\n"
     << "  if [ \"$COMP_CWORD\" -eq 1 ] || [[ \"$cur\" == -* ]]; then\n"
     << "    COMPREPLY=($(compgen -W \"$words\" -- \"$cur\"))\n"
     << "  else\n    COMPREPLY=($(compgen -f -- \"$cur\"))\n  fi\n"
     << "}\n"
     << "complete -o filenames -F _hyservo hyservo\n";
  return os.str();
}

std::string zsh_completion(const CLI::App& app) {
  return "#compdef hyservo\n# zsh completion for hyservo (`hyservo completion zsh`): the bash "
         "completion through zsh's bashcompinit.\nautoload -U +X bashcompinit && bashcompinit\n" +
         bash_completion(app);
}

std::string man_page(const CLI::App& app) {
  std::ostringstream os;
  os << ".TH HYSERVO 1 \"\" \"hyservo " << kVersion << "\" \"User Commands\"\n"
     << ".SH NAME\nhyservo \\- " << roff(without_name(app.get_description())) << "\n"
     << ".SH SYNOPSIS\n.B hyservo\n\\fICOMMAND\\fR [\\fIOPTIONS\\fR] [\\fIARGUMENTS\\fR]\n.br\n"
     << ".B hyservo help\n[\\fICOMMAND\\fR]\n"
     << ".SH DESCRIPTION\nhyservo runs scenario files (TOML) of a valve-controlled hydraulic "
        "cylinder under the saturated RISE controller of Bai et al. and the other controllers "
        "registered, checks the paper's conditions, and runs batches, Monte Carlo studies, "
        "tuning, frequency responses and identification over them. Every command is listed "
        "below with its options; hyservo help COMMAND prints the same.\n"
     << ".SH COMMANDS\n";
  for (const CLI::App* c : commands_of(app)) man_command(os, *c);
  os << ".SH EXIT STATUS\n.TP\n0\nsuccess\n.TP\n1\na run that failed (its result says why)\n"
     << ".TP\n2\nbad usage or bad input; nothing written\n.TP\n128 + N\nstopped by signal N "
        "(130 SIGINT, 143 SIGTERM); nothing written\n"
     << ".SH FILES\n.TP\n/usr/share/hyservo/scenarios\nthe shipped scenarios (under the "
        "installation prefix)\n.TP\n/usr/share/hyservo/tools\nthe figure and report scripts\n"
     << ".SH SEE ALSO\nThe README and docs/ of the source tree: docs/scenarios.md (every "
        "key), docs/identification.md, docs/fmu.md, docs/python.md.\n";
  return os.str();
}

}  // namespace hyservo::cli
