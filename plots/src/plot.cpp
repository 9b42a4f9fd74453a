// twin plot: the figure kinds, the checks of their CSV inputs, and gnuplot drawing
// one into a PNG.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <vector>

#include <unistd.h>

#include "gnuplot.hpp"
#include "twin/core/checked_input.hpp"
#include "twin/models/robot.hpp"
#include "twin/plots/plots.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::plots {

namespace fs = std::filesystem;

namespace {

// What --in names: one CSV, a folder of CSVs, or a comma-separated list of CSVs.
enum class Input { kFile, kFolder, kList };

struct Kind {
  const char* name;
  const char* script;                 // of plots/: kinds that differ only in input share one
  Input input;
  std::vector<std::string> columns;   // required, numeric unless in `text`
  std::vector<std::string> text;
  int width, height;                  // the script's default canvas
};

const std::vector<Kind>& kinds() {
  static const std::vector<Kind> k = {
      {"prediction", "prediction", Input::kFile, {"sample", "v", "v_pred", "a", "a_pred", "j", "j_pred"}, {}, 1200, 1500},
      {"compare", "prediction", Input::kList, {"sample", "v", "v_pred", "a", "a_pred", "j", "j_pred"}, {}, 1200, 1500},
      {"peaks", "peaks", Input::kFile, {"pose", "payload_kg", "max_a", "max_j"}, {"pose"}, 1200, 900},
      {"trace",
       "trace",
       Input::kFile,
       {"t", "q", "v", "a", "j", "q_measured", "v_bound", "a_upper", "a_lower", "j_bound", "target", "stop", "braking"},
       {},
       1200,
       1500},
      {"stops", "stops", Input::kFolder, {"t", "v", "stop", "braking"}, {}, 1200, 700},
      {"front", "front", Input::kFile, {"alpha", "gamma", "stop_rate", "time_ratio", "pareto"}, {}, 1000, 800},
      {"robustness", "robustness", Input::kFile, {"cell", "spread", "stops", "time_ratio_mean", "time_ratio_max"}, {}, 1000, 900},
  };
  return k;
}

const Kind& find_kind(const std::string& name) {
  std::string names;
  for (const Kind& k : kinds()) {
    if (name == k.name) return k;
    names += std::string(names.empty() ? "" : ", ") + k.name;
  }
  throw std::invalid_argument("KIND: unknown plot \"" + name + "\" (expected " + names + ")");
}

// What the checks learned about a CSV: its '#' comments as key -> value.
struct CsvInfo {
  std::map<std::string, std::string> comments;
  size_t rows = 0;
};

// gnuplot reads any text and draws what it can, so a wrong file would give a
// wrong or empty picture: the columns the script uses are checked here instead,
// with the file and line of the first problem.
CsvInfo check_csv(const std::string& path, const Kind& kind) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read (" + std::strerror(errno) + ")");
  CsvInfo info;
  std::vector<std::string> header;
  std::vector<int> index;  // of each required column in the header
  std::string line;
  for (long number = 1; core::read_line(in, line, path, number); ++number) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) {
        std::string key = line.substr(1, colon - 1), value = line.substr(colon + 1);
        key.erase(0, key.find_first_not_of(' '));
        value.erase(0, value.find_first_not_of(' '));
        info.comments[key] = value;
      }
      continue;
    }
    const std::vector<std::string> fields = sim::split_text(line, ',');
    if (header.empty()) {
      header = fields;
      for (const std::string& c : kind.columns) {
        const auto it = std::find(header.begin(), header.end(), c);
        if (it == header.end())
          throw std::runtime_error(path + ":" + std::to_string(number) + ": no column \"" + c + "\" in the header");
        index.push_back(static_cast<int>(it - header.begin()));
      }
      continue;
    }
    if (fields.size() != header.size())
      throw std::runtime_error(path + ":" + std::to_string(number) + ": " + std::to_string(fields.size()) +
                               " fields, the header has " + std::to_string(header.size()));
    for (size_t c = 0; c < kind.columns.size(); ++c) {
      const std::string& name = kind.columns[c];
      const std::string& value = fields[index[c]];
      if (std::find(kind.text.begin(), kind.text.end(), name) != kind.text.end()) {
        if (value.empty()) throw std::runtime_error(path + ":" + std::to_string(number) + ": " + name + " is empty");
        continue;
      }
      char* end = nullptr;
      const double x = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !std::isfinite(x))
        throw std::runtime_error(path + ":" + std::to_string(number) + ": " + name + " \"" + value +
                                 "\" is not a finite number");
    }
    ++info.rows;
  }
  if (header.empty()) throw std::runtime_error(path + ": no header line (expected " + kind.columns[0] + ",...)");
  if (info.rows == 0) throw std::runtime_error(path + ": no data rows");
  return info;
}

std::string unit_of_axis(const std::string& axis) { return axis == "E1" ? "mm" : "deg"; }

struct Picture {
  std::string variables;  // gnuplot assignments put before the script
  std::string title;      // default title
  std::string unit = "deg";
};

// One CSV that --in names, checked; a folder is refused here, where the kind is known.
CsvInfo check_file(const Kind& kind, const std::string& path) {
  if (fs::is_directory(path))
    throw std::invalid_argument("--in: " + path + " is a folder, " + kind.name +
                                (kind.input == Input::kList ? " plots a list of CSVs" : " plots one CSV"));
  return check_csv(path, kind);
}

// What a CSV of `twin evaluate --predictions DIR` is of, from its place
// DIR/<model>/<AXIS>/<recording>_<k>.csv and its comments. Off that layout the axis
// and model are empty and the motion is the file's name.
struct PredictionFile {
  std::string axis, model, motion;
};

PredictionFile prediction_file(const std::string& in, const CsvInfo& info) {
  const fs::path path(in);
  PredictionFile f;
  const std::string axis = path.parent_path().filename().string();
  if (models::axis_index(axis) < 0) {
    f.motion = path.filename().string();
    return f;
  }
  f.axis = axis;
  f.model = path.parent_path().parent_path().filename().string();
  const std::string stem = path.stem().string();
  const size_t underscore = stem.rfind('_');
  f.motion = (info.comments.count("recording") ? info.comments.at("recording") : path.filename().string()) +
             (underscore == std::string::npos ? "" : ", test motion " + stem.substr(underscore + 1));
  return f;
}

// One item of a list --in: LABEL=PATH or PATH. It is split at the last '=' so that
// a label may hold one ("alpha=0.2"); an item naming an existing file is a path whole.
struct Labelled {
  std::string label, path;
};

std::vector<Labelled> parse_list(const std::string& in) {
  std::vector<Labelled> items;
  for (const std::string& item : sim::split_text(in, ',')) {
    Labelled l;
    const size_t eq = item.rfind('=');
    if (eq == std::string::npos || fs::exists(item)) {
      l.path = item;
    } else {
      l.label = item.substr(0, eq);
      l.path = item.substr(eq + 1);
      if (l.label.empty()) throw std::invalid_argument("--in: \"" + item + "\": an empty label before '='");
    }
    if (l.path.empty()) throw std::invalid_argument("--in: an item without a file in \"" + in + "\"");
    items.push_back(l);
  }
  return items;
}

// Several predictions of one motion (compare): each file checked, the files shown
// to be of one motion, the labels completed, and the lists handed to gnuplot as
// arrays (any path, any label: no word splitting).
Picture prepare_list(const Kind& kind, const std::string& in) {
  const std::vector<Labelled> items = parse_list(in);
  if (items.size() < 2)
    throw std::invalid_argument("--in: " + std::string(kind.name) +
                                " overlays two or more CSVs, comma-separated (prediction plots one)");
  std::vector<CsvInfo> infos;
  std::vector<PredictionFile> files;
  for (const Labelled& item : items) {
    infos.push_back(check_file(kind, item.path));
    files.push_back(prediction_file(item.path, infos.back()));
  }
  // Every prediction is drawn against the first file's truth, row by row.
  const auto recording = [&](size_t i) {
    const auto it = infos[i].comments.find("recording");
    return it == infos[i].comments.end() ? std::string() : it->second;
  };
  for (size_t i = 1; i < items.size(); ++i) {
    if (infos[i].rows != infos[0].rows)
      throw std::runtime_error(items[i].path + ": " + std::to_string(infos[i].rows) + " rows, " + items[0].path +
                               " has " + std::to_string(infos[0].rows) + " (compare needs predictions of one motion)");
    if (!recording(0).empty() && !recording(i).empty() && recording(i) != recording(0))
      throw std::runtime_error(items[i].path + ": a prediction of " + recording(i) + ", " + items[0].path + " of " +
                               recording(0));
  }
  Picture p;
  if (!files[0].axis.empty()) p.unit = unit_of_axis(files[0].axis);
  p.title = (files[0].axis.empty() ? "" : files[0].axis + ": ") + "truth against " + std::to_string(items.size()) +
            " predictions, " + files[0].motion;
  std::string paths, labels;
  for (size_t i = 0; i < items.size(); ++i) {
    // Unlabelled, a file is called by its model where that tells it apart, else by its path.
    std::string label = items[i].label;
    if (label.empty()) {
      const std::string& model = files[i].model;
      const bool unique = !model.empty() && std::count_if(files.begin(), files.end(), [&](const PredictionFile& f) {
                                              return f.model == model;
                                            }) == 1;
      label = unique ? model : items[i].path;
    }
    paths += (i == 0 ? "" : ", ") + gp_string(items[i].path);
    labels += (i == 0 ? "" : ", ") + gp_string(label);
  }
  const std::string n = std::to_string(items.size());
  p.variables = "array file[" + n + "] = [" + paths + "]; array label[" + n + "] = [" + labels + "]; ";
  return p;
}

// A folder of playbacks (stops): every CSV in it, in name order, handed to gnuplot
// as one blank-separated list.
Picture prepare_folder(const Kind& kind, const std::string& in) {
  if (!fs::is_directory(in)) throw std::invalid_argument("--in: " + in + " is not a folder (" + kind.name +
                                                         " plots every CSV in a folder)");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(in))
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::invalid_argument("--in: no .csv files in " + in);
  Picture p;
  std::string list;
  for (const std::string& f : files) {
    // gnuplot's word() splits the list at blanks and respects double quotes only.
    if (f.find_first_of(" \t\"") != std::string::npos)
      throw std::invalid_argument("--in: " + f + ": a blank or a double quote in the path");
    const CsvInfo info = check_csv(f, kind);
    if (info.comments.count("axis")) p.unit = unit_of_axis(info.comments.at("axis"));
    list += (list.empty() ? "" : " ") + f;
    if (p.title.empty()) {
      p.title = std::to_string(files.size()) + " playbacks";
      if (info.comments.count("axis")) p.title = info.comments.at("axis") + ", " + p.title;
      if (info.comments.count("pose")) p.title += ", " + info.comments.at("pose");
    }
  }
  p.variables = "files=" + gp_string(list) + "; ";
  return p;
}

// A closed-loop trace: its axis, pose, payload and whether it reached, from its comments.
void describe_trace(const CsvInfo& info, Picture* p) {
  const auto& c = info.comments;
  if (c.count("axis")) p->unit = unit_of_axis(c.at("axis"));
  p->title = "closed loop";
  if (c.count("axis")) p->title = c.at("axis") + ", " + p->title;
  if (c.count("pose")) p->title += ", pose " + c.at("pose");
  if (c.count("payload_kg")) {
    char buf[64];
    std::snprintf(buf, sizeof buf, ", %g kg", std::atof(c.at("payload_kg").c_str()));
    p->title += buf;
  }
  if (c.count("reached")) p->title += c.at("reached") == "1" ? " (reached)" : " (not reached)";
}

// Reads and checks the input, and says what the picture is of (title, units) from
// the file's comments and place.
Picture prepare(const Kind& kind, const std::string& in) {
  if (kind.input == Input::kList) return prepare_list(kind, in);
  if (kind.input == Input::kFolder) return prepare_folder(kind, in);
  Picture p;
  const CsvInfo info = check_file(kind, in);
  const std::string name = kind.name;
  if (name == "prediction") {
    const PredictionFile f = prediction_file(in, info);
    if (!f.axis.empty()) p.unit = unit_of_axis(f.axis);
    p.title = (f.axis.empty() ? "" : f.axis + ", " + f.model + ": ") + "truth against prediction, " + f.motion;
  } else if (name == "peaks") {
    const std::string axis = info.comments.count("axis") ? info.comments.at("axis") : "";
    if (!axis.empty()) p.unit = unit_of_axis(axis);
    p.title = (axis.empty() ? "" : axis + ": ") + std::string("maximum acceleration and jerk by payload and pose");
  } else if (name == "trace") {
    describe_trace(info, &p);
  } else if (name == "front") {
    p.title = "(alpha, gamma): controlled stops against time, " + std::to_string(info.rows) + " pairs";
  } else if (name == "robustness") {
    p.title = "cells unlike our model: stops and time ratio, " + std::to_string(info.rows) + " cells";
  }
  p.variables = "in=" + gp_string(in) + "; ";
  return p;
}

// The canvas: the kind's default or --size, checked with the other options
// before any input is read.
void check_request(const PlotRequest& o, const Kind& kind, int* width, int* height) {
  *width = kind.width;
  *height = kind.height;
  if (!o.size.empty()) {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(o.size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 100 || h < 100 || w > 10000 || h > 10000)
      throw std::invalid_argument("--size: expected WIDTHxHEIGHT in pixels (100..10000), got \"" + o.size + "\"");
    *width = w;
    *height = h;
  }
  if (!o.unit.empty() && o.unit != "deg" && o.unit != "mm")
    throw std::invalid_argument("--unit: expected deg or mm, got \"" + o.unit + "\"");
  if (o.squared && std::string(kind.script) != "prediction")
    throw std::invalid_argument("--squared: only for the prediction and compare plots");
  std::string extension = fs::path(o.out).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension != ".png")
    throw std::invalid_argument("--out: " + o.out + ": the plots are PNG; name the file *.png");
}

// gnuplot writes its picture as it goes: into `temporary`, checked whole here
// (removed when not); returns the PNG's size.
void draw_into(const std::string& temporary, const std::string& program, const std::string& in, int* w, int* h) {
  std::string output;
  const int status = run_gnuplot(program, &output);
  if (status == 0 && is_png(temporary, w, h)) return;
  std::error_code ignored;
  fs::remove(temporary, ignored);
  if (status == 127 && output.find(kExecFailed) != std::string::npos)
    throw std::runtime_error("gnuplot: not found on PATH (install gnuplot-nox)");
  if (status != 0) throw std::runtime_error("gnuplot failed on " + in + ": " + last_line(output));
  throw std::runtime_error("gnuplot wrote no PNG for " + in);
}

}  // namespace

nlohmann::json draw_plot(const PlotRequest& o) {
  const Kind& kind = find_kind(o.kind);
  int width = 0, height = 0;
  check_request(o, kind, &width, &height);
  const Picture p = prepare(kind, o.in);
  const char* script = plot_script_text(kind.script);
  if (!script) throw std::logic_error(std::string("no built-in script for ") + kind.script);

  const fs::path out(o.out);
  if (fs::is_directory(out)) throw std::invalid_argument("--out: " + o.out + " is a folder");
  if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
  const std::string temporary =
      (out.parent_path() / ("." + out.filename().string() + ".tmp" + std::to_string(getpid()) + ".png")).string();
  const std::string program = p.variables + "out=" + gp_string(temporary) +
                              "; ttl=" + gp_string(o.title.empty() ? p.title : o.title) +
                              "; unit=" + gp_string(o.unit.empty() ? p.unit : o.unit) + "; w=" + std::to_string(width) +
                              "; h=" + std::to_string(height) + "; squared=" + (o.squared ? "1" : "0") + "\n" + script;
  int w = 0, h = 0;
  draw_into(temporary, program, o.in, &w, &h);
  std::error_code error;
  fs::rename(temporary, out, error);
  if (error) {
    fs::remove(temporary, error);
    throw std::runtime_error(o.out + ": cannot write (" + error.message() + ")");
  }
  return {{"file", o.out}, {"kind", kind.name}, {"input", o.in}, {"width", w}, {"height", h}};
}

}  // namespace twin::plots
