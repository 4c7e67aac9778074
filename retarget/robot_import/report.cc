#include "retarget/robot_import/report.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <map>

namespace kinema::robot_import {
namespace {

// A table cell: pipes escaped, line breaks as spaces.
std::string Cell(const std::string& text) {
  std::string cell;
  for (char c : text) {
    if (c == '|') {
      cell += "\\|";
    } else if (c == '\n' || c == '\r') {
      cell += ' ';
    } else {
      cell += c;
    }
  }
  return cell;
}

std::string Code(const std::string& text) { return "`" + Cell(text) + "`"; }

std::string Line(int line) { return line > 0 ? std::to_string(line) : "(new)"; }

std::string Megabytes(std::uintmax_t bytes) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f MB", static_cast<double>(bytes) / 1e6);
  return buffer;
}

std::string Mass(double kg) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3f", kg);
  return buffer;
}

std::uintmax_t TotalBytes(const std::vector<AssetFile>& assets) {
  std::uintmax_t bytes = 0;
  for (const AssetFile& a : assets) bytes += a.bytes;
  return bytes;
}

std::string AssetCounts(const std::vector<AssetFile>& assets) {
  std::map<std::string, int> counts;
  for (const AssetFile& a : assets) ++counts[a.kind];
  std::string text;
  for (const auto& [kind, count] : counts) {
    const std::string plural = kind == "mesh" ? "meshes" : kind + "s";
    text += (text.empty() ? "" : ", ") + std::to_string(count) + " " + (count == 1 ? kind : plural);
  }
  return text.empty() ? "no mesh or texture files" : text;
}

std::string Joined(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

std::string Figures(const Verification& v) {
  return "nq=" + std::to_string(v.figures.nq) + " nv=" + std::to_string(v.figures.nv) +
         " nu=" + std::to_string(v.figures.nu) + " nbody=" + std::to_string(v.figures.nbody) +
         " mass=" + Mass(v.figures.mass) + " kg";
}

}  // namespace

std::string ReportMarkdown(const ImportSummary& s) {
  std::string md = "# Import report: " + s.robot + "\n\n";
  md += "Converted for MuJoCo " + std::string(mj_versionString()) +
        " by `kinema_robot import`. Every change is listed with its line in the source file; "
        "everything MuJoCo 2.2.2 cannot express is listed under \"Not carried over\".\n\n";

  md += "## Source\n\n";
  md += "- folder: `" + s.source_dir + "`\n";
  md += "- robot: `" + s.robot + "`\n";
  md += "- scenes: " + (s.scenes.empty() ? std::string("none") : Code(Joined(s.scenes))) + "\n";
  if (!s.not_converted.empty()) {
    md += "- not converted (neither the robot nor a scene that includes it): " +
          Code(Joined(s.not_converted)) + "\n";
  }
  md += "- meshes and textures: " +
        (s.meshes_dir.empty()
             ? std::string("the model's meshdir/texturedir")
             : "the model's meshdir/texturedir, then `" + s.meshes_dir + "` (--meshes)") +
        "\n";
  md += "- licence: `" + s.licence + "`\n\n";

  md += "## Files written\n\n| file | what |\n| --- | --- |\n";
  for (const FileOutcome& f : s.files) {
    md += "| " + Code(f.name) + " | " + f.role + ": " +
          (f.changes == 0 ? std::string("no change needed (copied)")
                          : std::to_string(f.changes) + " change" + (f.changes == 1 ? "" : "s")) +
          " |\n";
  }
  md += "| assets | " + AssetCounts(s.assets) + " (" + Megabytes(TotalBytes(s.assets)) +
        "), the files the model references, in its meshdir/texturedir layout |\n";
  md += "| " + Code(Joined(s.provenance)) + " | licence and provenance, copied unchanged |\n";
  md += "| `import_report.md` | this report |\n\n";

  md += "## Changes\n\n";
  for (const FileOutcome& f : s.files) {
    md += "### " + f.name + "\n\n";
    if (f.changes == 0) {
      md += "No change needed: the file loads in MuJoCo 2.2.2 as it is.\n\n";
      continue;
    }
    md += "| line | element | change | why |\n| --- | --- | --- | --- |\n";
    std::vector<const Change*> changes;
    for (const Change& c : s.changes) {
      if (c.file == f.name) changes.push_back(&c);
    }
    std::stable_sort(changes.begin(), changes.end(),
                     [](const Change* a, const Change* b) { return a->line < b->line; });
    for (const Change* change : changes) {
      const Change& c = *change;
      md += "| " + Line(c.line) + " | " + Code(c.element) + " | " + Code(c.change) + " | " +
            Cell(c.why) + " |\n";
    }
    md += "\n";
  }

  md += "## Not carried over\n\n";
  if (s.losses.empty()) {
    md += "Nothing: every attribute and element has its MuJoCo 2.2.2 equivalent.\n\n";
  } else {
    md +=
        "| file | line | element | what | effect in MuJoCo 2.2.2 |\n| --- | --- | --- | --- | --- "
        "|\n";
    std::vector<const Loss*> losses;
    for (const Loss& l : s.losses) losses.push_back(&l);
    std::stable_sort(losses.begin(), losses.end(), [](const Loss* a, const Loss* b) {
      return a->file != b->file ? a->file < b->file : a->line < b->line;
    });
    for (const Loss* loss : losses) {
      const Loss& l = *loss;
      md += "| " + l.file + " | " + Line(l.line) + " | " + Code(l.element) + " | " + Code(l.what) +
            " | " + Cell(l.effect) + " |\n";
    }
    md += "\n";
  }

  md += "## Verification in MuJoCo " + std::string(mj_versionString()) + "\n\n";
  md += "| model | loads | nq | nv | nu | nbody | mass [kg] | actuators as in MuJoCo 3 |\n";
  md += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const Verification& v : s.verified) {
    md += "| " + Code(v.file) + " | yes | " + std::to_string(v.figures.nq) + " | " +
          std::to_string(v.figures.nv) + " | " + std::to_string(v.figures.nu) + " | " +
          std::to_string(v.figures.nbody) + " | " + Mass(v.figures.mass) + " | " +
          std::to_string(v.actuators_matching) + " of " + std::to_string(v.actuators_checked) +
          " |\n";
  }
  md +=
      "\nEach model was loaded from this folder with `mj_loadXML`. \"Actuators as in MuJoCo "
      "3\": the compiled gain, bias and dynamics types and parameters and the ranges the "
      "import wrote, compared with what MuJoCo 3 compiles from the source (its actuator "
      "shortcuts and class defaults, damping ratio turned into kv as its compiler does).\n";
  for (const Verification& v : s.verified) {
    if (!v.warning.empty())
      md += "\nMuJoCo's warning for `" + v.file + "`: " + Cell(v.warning) + "\n";
  }
  return md;
}

std::string SummaryText(const ImportSummary& s) {
  std::string text;
  for (const FileOutcome& f : s.files) {
    text += "  " + f.name + " (" + f.role + "): " +
            (f.changes == 0 ? std::string("no change needed")
                            : std::to_string(f.changes) + " change" + (f.changes == 1 ? "" : "s")) +
            "\n";
  }
  text += "  copied " + AssetCounts(s.assets) + " (" + Megabytes(TotalBytes(s.assets)) + "), " +
          Joined(s.provenance) + "\n";
  text += "  not carried over: " +
          (s.losses.empty() ? std::string("nothing")
                            : std::to_string(s.losses.size()) + " item" +
                                  (s.losses.size() == 1 ? "" : "s") + " (see the report)") +
          "\n";
  for (const Verification& v : s.verified) {
    text += "  loads in MuJoCo " + std::string(mj_versionString()) + ": " + v.file + " " +
            Figures(v) + "\n";
  }
  text += "  report: " + s.report + "\n";
  return text;
}

}  // namespace kinema::robot_import
