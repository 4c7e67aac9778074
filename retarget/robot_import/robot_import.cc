#include "retarget/robot_import/robot_import.h"

#include <filesystem>
#include <fstream>
#include <map>

#include "retarget/robot_import/actuator_check.h"
#include "retarget/robot_import/actuator_conversion.h"
#include "retarget/robot_import/assets.h"
#include "retarget/robot_import/default_classes.h"
#include "retarget/robot_import/fallback.h"
#include "retarget/robot_import/keyframes.h"
#include "retarget/robot_import/mjcf_files.h"
#include "retarget/robot_import/model_selection.h"
#include "retarget/robot_import/syntax_conversions.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;

constexpr char kReportName[] = "import_report.md";

fs::path Absolute(const std::string& path) { return fs::absolute(path).lexically_normal(); }

bool IsEmptyDir(const fs::path& path) {
  std::error_code error;
  return fs::is_empty(path, error) && !error;
}

void CheckInputs(const ImportOptions& o) {
  std::error_code error;
  if (o.mjcf_dir.empty()) throw ImportError("no MJCF_DIR given");
  if (!fs::exists(o.mjcf_dir, error))
    throw ImportError("MJCF_DIR " + o.mjcf_dir + " does not exist");
  if (!fs::is_directory(o.mjcf_dir, error)) {
    throw ImportError("MJCF_DIR " + o.mjcf_dir + " is not a folder");
  }
  if (o.out_dir.empty()) throw ImportError("no OUT_DIR given");
  if (!o.meshes_dir.empty() && !fs::is_directory(o.meshes_dir, error)) {
    throw ImportError("--meshes " + o.meshes_dir + ": no such folder");
  }
  if (!o.licence.empty() && !fs::is_regular_file(o.licence, error)) {
    throw ImportError("--licence " + o.licence + ": no such file");
  }
  if (fs::exists(o.out_dir, error)) {
    if (fs::equivalent(o.out_dir, o.mjcf_dir, error)) {
      throw ImportError("OUT_DIR " + o.out_dir +
                        " is the model folder: choose another folder "
                        "(the source files are never overwritten)");
    }
    if (!fs::is_directory(o.out_dir, error)) {
      throw ImportError("OUT_DIR " + o.out_dir + " exists and is not a folder");
    }
    if (!o.force && !IsEmptyDir(o.out_dir)) {
      throw ImportError("output folder " + o.out_dir +
                        " exists and is not empty: give --force to write into it");
    }
  }
}

// The output folder, removed again when the import fails and created it.
class OutputFolder {
 public:
  explicit OutputFolder(fs::path path) : path_(std::move(path)) {
    std::error_code error;
    created_ = !fs::exists(path_, error);
    fs::create_directories(path_, error);
    if (error) throw ImportError("cannot create " + path_.string() + ": " + error.message());
  }
  ~OutputFolder() {
    std::error_code error;
    if (created_ && !kept_) fs::remove_all(path_, error);
  }
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  void Keep() { kept_ = true; }

 private:
  fs::path path_;
  bool created_ = false;
  bool kept_ = false;
};

// A one-line comment at the top of a converted file, after any XML declaration.
void MarkConverted(MjcfFile* file) {
  const std::string text = " Converted for MuJoCo 2.2.2 by kinema_robot import from " + file->name +
                           " (written for MuJoCo 3.x); every change is listed in " + kReportName +
                           ". ";
  tinyxml2::XMLComment* comment = file->doc.NewComment(text.c_str());
  tinyxml2::XMLNode* first = file->doc.FirstChild();
  if (first != nullptr && first->ToDeclaration() != nullptr) {
    file->doc.InsertAfterChild(first, comment);
  } else {
    file->doc.InsertFirstChild(comment);
  }
}

std::string Names(const std::vector<MjcfFile*>& files) {
  std::string text;
  for (const MjcfFile* f : files) text += (text.empty() ? "" : ", ") + f->name;
  return text;
}

void WriteReport(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw ImportError("cannot write " + path);
}

}  // namespace

ImportSummary ImportRobot(const ImportOptions& options, const ProgressFn& progress) {
  const auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  CheckInputs(options);
  const fs::path source = Absolute(options.mjcf_dir);
  const fs::path out = Absolute(options.out_dir);
  const ModelSelection selection = SelectModelFiles(source.string(), options.model);
  say("robot " + selection.robot +
      (selection.scenes.empty() ? std::string(", no scene") : ", scene " + selection.scenes[0]) +
      (selection.scenes.size() > 1 ? " and " + std::to_string(selection.scenes.size() - 1) + " more"
                                   : ""));

  MjcfFileSet files(source.string());
  files.Add(selection.robot);
  for (const std::string& scene : selection.scenes) files.Add(scene);
  std::vector<std::string> roots = {selection.robot};
  roots.insert(roots.end(), selection.scenes.begin(), selection.scenes.end());

  OutputFolder folder(out);
  ChangeLog log;
  std::map<std::string, ActuatorPlan> plans;
  std::map<std::string, std::vector<MjcfFile*>> converted_in;  // by root

  // Conversions that need no compiled model, file by file.
  for (const std::string& root : roots) {
    std::vector<MjcfFile*>& pending = converted_in[root];
    for (MjcfFile* file : files.Closure(root)) {
      if (!file->converted) pending.push_back(file);
    }
    if (pending.empty()) continue;
    const size_t changes_before = log.changes().size();
    std::vector<ElementRef> elements = files.Elements(root);
    ConvertSyntax(*files.Find(root), elements, DefaultClasses::Read(elements), &log);
    elements = files.Elements(root);
    const DefaultClasses classes = DefaultClasses::Read(elements);
    NormaliseKeyframes(elements, &log);
    plans[root] = PlanActuators(elements, classes, &log);
    for (MjcfFile* file : pending) file->converted = true;
    say("read " + Names(pending) + ": " + std::to_string(log.changes().size() - changes_before) +
        " changes, " + std::to_string(plans[root].rewrites.size()) +
        " actuators to rewrite as <general>");
  }

  // Meshes, textures, licence.
  std::vector<AssetFile> assets;
  for (const std::string& root : roots) {
    for (AssetFile& asset :
         FindAssets(files.Elements(root), source.string(), options.meshes_dir, &log)) {
      bool known = false;
      for (const AssetFile& a : assets) known = known || a.dest == asset.dest;
      if (!known) assets.push_back(std::move(asset));
    }
  }
  CopyAssets(assets, out.string());
  const Provenance provenance = CopyProvenance(source.string(), options.licence, out.string());
  say("copied " + std::to_string(assets.size()) + " asset files and " +
      std::to_string(provenance.copied.size()) + " licence/provenance files");

  // Pass 2 on each model compiled without its keyframes.
  std::map<const tinyxml2::XMLElement*, ActuatorExpectation> expected;
  for (const std::string& root : roots) {
    const LoadResult loaded =
        LoadConverted(files, root, out.string(), WriteMode::kIntermediate, options.max_fixes, &log);
    const std::vector<ElementRef> elements = files.Elements(root);
    ActuatorPlan& plan = plans[root];
    CompleteActuators(&plan, elements, *loaded.model, &log);
    CheckKeyframes(elements, converted_in[root], *loaded.model, &log);
    expected.insert(plan.expected.begin(), plan.expected.end());
    int dampratios = 0, ranges = 0;
    for (const ActuatorRewrite& rw : plan.rewrites) {
      dampratios += rw.dampratio > 0;
      ranges += rw.inheritrange > 0;
    }
    say("pass 1: " + root + " loads in MuJoCo 2.2.2 (keyframes left out): kv of " +
        std::to_string(dampratios) + " actuators from dampratio, " + std::to_string(ranges) +
        " inherited ranges, " + std::to_string(plan.force_ranges.size()) +
        " actuator force ranges, keyframe sizes checked");
  }

  // The final files, loaded until a whole round changes nothing.
  std::vector<MjcfFile*> all = files.Closure(selection.robot);
  for (const std::string& scene : selection.scenes) {
    for (MjcfFile* file : files.Closure(scene)) {
      if (std::find(all.begin(), all.end(), file) == all.end()) all.push_back(file);
    }
  }
  for (MjcfFile* file : all) {
    if (file->changed) MarkConverted(file);
  }
  std::vector<Verification> verified;
  for (int round = 0; round < 3; ++round) {
    const size_t before = log.changes().size();
    verified.clear();
    for (const std::string& root : roots) {
      LoadResult loaded =
          LoadConverted(files, root, out.string(), WriteMode::kFinal, options.max_fixes, &log);
      Verification v;
      v.file = root;
      v.figures = Figures(*loaded.model);
      v.warning = OneLine(loaded.message);
      verified.push_back(v);
    }
    if (log.changes().size() == before) break;
  }
  for (Verification& v : verified) {
    const LoadResult loaded = LoadModel((out / v.file).string());
    if (!loaded.model) {
      throw ImportError(v.file + " does not load in MuJoCo 2.2.2: " + OneLine(loaded.message));
    }
    const ActuatorCheck check =
        CheckActuators(expected, files.Elements(v.file), *loaded.model, &log);
    v.actuators_checked = check.checked;
    v.actuators_matching = check.matching;
    say("verified: " + v.file + " loads in MuJoCo 2.2.2, nq=" + std::to_string(v.figures.nq) +
        " nv=" + std::to_string(v.figures.nv) + " nu=" + std::to_string(v.figures.nu) +
        " nbody=" + std::to_string(v.figures.nbody) + "; " + std::to_string(check.matching) +
        " of " + std::to_string(check.checked) + " actuators as in MuJoCo 3");
  }

  ImportSummary summary;
  // As given: a report shipped with a model names no folder of the machine it was made on.
  summary.source_dir = options.mjcf_dir;
  summary.out_dir = out.string();
  summary.meshes_dir = options.meshes_dir;
  summary.robot = selection.robot;
  summary.scenes = selection.scenes;
  summary.not_converted = selection.others;
  for (const MjcfFile* file : all) {
    const bool scene = std::find(selection.scenes.begin(), selection.scenes.end(), file->name) !=
                       selection.scenes.end();
    summary.files.push_back({file->name,
                             file->name == selection.robot ? "robot"
                             : scene                       ? "scene"
                                                           : "included",
                             file->changed ? std::max(1, log.ChangesIn(file->name)) : 0});
  }
  summary.assets = assets;
  summary.licence =
      options.licence.empty()
          ? (fs::path(options.mjcf_dir) / fs::path(provenance.licence).filename()).string()
          : options.licence;
  summary.provenance = provenance.copied;
  summary.changes = log.changes();
  summary.losses = log.losses();
  summary.verified = verified;
  summary.report = (out / kReportName).string();
  WriteReport(summary.report, ReportMarkdown(summary));
  folder.Keep();
  return summary;
}

}  // namespace kinema::robot_import
