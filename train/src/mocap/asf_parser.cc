#include "gaitsynth/train/mocap/asf_parser.h"

#include <cmath>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"
#include "text_scanner.h"

namespace gaitsynth::train {

using mocap_internal::EqualsIgnoreCase;
using mocap_internal::Fail;
using mocap_internal::LineScanner;
using mocap_internal::ParseDouble;
using mocap_internal::ParseInt;
using mocap_internal::Quote;
using mocap_internal::Tokenizer;

int DofAxis(Dof dof) {
  switch (dof) {
    case Dof::kRx:
    case Dof::kTx:
      return 0;
    case Dof::kRy:
    case Dof::kTy:
      return 1;
    case Dof::kRz:
    case Dof::kTz:
      return 2;
    case Dof::kL:
      return -1;
  }
  return -1;
}

const char* DofName(Dof dof) {
  switch (dof) {
    case Dof::kRx: return "rx";
    case Dof::kRy: return "ry";
    case Dof::kRz: return "rz";
    case Dof::kTx: return "tx";
    case Dof::kTy: return "ty";
    case Dof::kTz: return "tz";
    case Dof::kL: return "l";
  }
  return "?";
}

int Skeleton::FindBone(const std::string& bone_name) const {
  for (std::size_t i = 0; i < bones.size(); ++i) {
    if (bones[i].name == bone_name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

bool ParseDofToken(std::string_view token, Dof* dof) {
  static const struct {
    const char* name;
    Dof dof;
  } kTokens[] = {{"rx", Dof::kRx}, {"ry", Dof::kRy}, {"rz", Dof::kRz}, {"tx", Dof::kTx},
                 {"ty", Dof::kTy}, {"tz", Dof::kTz}, {"l", Dof::kL}};
  for (const auto& t : kTokens) {
    if (EqualsIgnoreCase(token, t.name)) {
      *dof = t.dof;
      return true;
    }
  }
  return false;
}

// "XYZ", "zyx", ...: a permutation of the three axes.
bool ParseAxisOrder(std::string_view token, AxisOrder* order) {
  if (token.size() != 3) return false;
  bool used[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {
    char c = token[i];
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
    const int axis = c == 'X' ? 0 : c == 'Y' ? 1 : c == 'Z' ? 2 : -1;
    if (axis < 0 || used[axis]) return false;
    used[axis] = true;
    (*order)[i] = axis;
  }
  return true;
}

// State of the whole-file parse; one method per kind of line.
class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& origin) : scanner_(text), origin_(origin) {
    skeleton_.source = origin;
  }

  Skeleton Parse() {
    std::string_view line;
    while (scanner_.Next(&line)) {
      line_ = scanner_.line_number();
      Tokenizer tokens(line, true);
      std::string_view first;
      const bool has_token = tokens.Next(&first);
      // documentation is free text up to the next ':' keyword
      if (section_ == Section::kDocumentation && !(has_token && first[0] == ':')) {
        if (!skeleton_.documentation.empty()) skeleton_.documentation += '\n';
        skeleton_.documentation += std::string(Tokenizer(line, false).Rest());
        continue;
      }
      if (!has_token) continue;
      if (first[0] == ':') {
        BeginSection(first, &tokens);
        continue;
      }
      switch (section_) {
        case Section::kNone:
          Fail(origin_, line_, "expected a ':' keyword (e.g. ':version', ':units'), got " + Quote(first));
        case Section::kUnits:
          UnitsLine(first, &tokens);
          break;
        case Section::kRoot:
          RootLine(first, &tokens);
          break;
        case Section::kBonedata:
          BonedataLine(line, first, &tokens);
          break;
        case Section::kHierarchy:
          HierarchyLine(first, &tokens);
          break;
        case Section::kDocumentation:
          break;
      }
    }
    line_ = scanner_.end_line();
    EndSection(true);
    const int end = line_;
    if (!seen_root_) Fail(origin_, end, "expected a ':root' section, the file ended without one");
    if (!seen_bonedata_) Fail(origin_, end, "expected a ':bonedata' section, the file ended without one");
    if (!seen_hierarchy_) {
      Fail(origin_, end, "expected a ':hierarchy' section, the file ended without one");
    }
    ConvertAngles();
    return std::move(skeleton_);
  }

 private:
  enum class Section { kNone, kUnits, kDocumentation, kRoot, kBonedata, kHierarchy };

  // a bone block being read
  struct OpenBone {
    Bone bone;
    bool has_id = false, has_name = false, has_direction = false, has_length = false;
    bool has_axis = false, has_dof = false, has_limits = false;
  };

  void BeginSection(std::string_view keyword, Tokenizer* tokens) {
    EndSection();
    auto once = [&](bool* seen) {
      if (*seen) Fail(origin_, line_, "duplicate section " + Quote(keyword));
      *seen = true;
    };
    if (keyword == ":version") {
      skeleton_.version = std::string(tokens->Rest());
      section_ = Section::kNone;
    } else if (keyword == ":name") {
      skeleton_.name = std::string(tokens->Rest());
      section_ = Section::kNone;
    } else if (keyword == ":units") {
      once(&seen_units_);
      section_ = Section::kUnits;
    } else if (keyword == ":documentation") {
      section_ = Section::kDocumentation;
    } else if (keyword == ":root") {
      once(&seen_root_);
      section_ = Section::kRoot;
      root_line_ = line_;
    } else if (keyword == ":bonedata") {
      once(&seen_bonedata_);
      section_ = Section::kBonedata;
    } else if (keyword == ":hierarchy") {
      once(&seen_hierarchy_);
      if (!seen_bonedata_) Fail(origin_, line_, "expected ':bonedata' before ':hierarchy'");
      section_ = Section::kHierarchy;
      hierarchy_line_ = line_;
    } else {
      Fail(origin_, line_, "unknown section " + Quote(keyword) +
                               " (expected :version, :name, :units, :documentation, :root, "
                               ":bonedata or :hierarchy)");
    }
    if (section_ != Section::kNone && section_ != Section::kDocumentation && !tokens->AtEnd()) {
      Fail(origin_, line_, "expected nothing after " + Quote(keyword) + ", got " +
                               Quote(tokens->Rest()));
    }
  }

  // Checks that the section being left is complete.
  void EndSection(bool at_eof = false) {
    const std::string when = at_eof ? ", the file ended" : "";
    if (section_ == Section::kRoot && !root_has_order_) {
      Fail(origin_, line_, "expected 'order' in the :root section begun at line " +
                               std::to_string(root_line_) + when);
    }
    if (section_ == Section::kBonedata && in_bone_) {
      Fail(origin_, line_, "expected 'end' of the bone block begun at line " +
                               std::to_string(open_.bone.line) + when);
    }
    if (section_ == Section::kHierarchy && !hierarchy_ended_) {
      Fail(origin_, line_, std::string("expected ") +
                               (hierarchy_begun_ ? "'end' of :hierarchy" : "'begin' after :hierarchy") +
                               " (section begun at line " + std::to_string(hierarchy_line_) + ")" + when);
    }
  }

  double Number(std::string_view token, const char* field, bool allow_infinite = false) const {
    double v = 0.0;
    if (!ParseDouble(token, &v, allow_infinite)) {
      Fail(origin_, line_, std::string("expected a ") + (allow_infinite ? "" : "finite ") +
                               "number for '" + field + "', got " + Quote(token));
    }
    return v;
  }

  // Reads exactly n numbers for field from tokens.
  void Numbers(Tokenizer* tokens, const char* field, int n, double* out) const {
    std::string_view tok;
    int got = 0;
    while (tokens->Next(&tok)) {
      if (got == n) {
        Fail(origin_, line_, "expected " + std::to_string(n) + " values after '" + field +
                                 "', got more: " + Quote(tok));
      }
      out[got++] = Number(tok, field);
    }
    if (got != n) {
      Fail(origin_, line_, "expected " + std::to_string(n) + " values after '" + field + "', got " +
                               std::to_string(got));
    }
  }

  void ExpectEnd(Tokenizer* tokens, std::string_view after) const {
    if (!tokens->AtEnd()) {
      Fail(origin_, line_, "expected nothing after " + Quote(after) + ", got " + Quote(tokens->Rest()));
    }
  }

  void UnitsLine(std::string_view key, Tokenizer* tokens) {
    std::string_view value;
    if (!tokens->Next(&value)) Fail(origin_, line_, "expected a value after " + Quote(key) + " in :units");
    if (key == "mass" || key == "length") {
      double v = 0.0;
      if (!ParseDouble(value, &v) || !(v > 0.0)) {
        Fail(origin_, line_, "bad units: expected a positive finite number for '" + std::string(key) +
                                 "', got " + Quote(value));
      }
      (key == "mass" ? skeleton_.mass_unit : skeleton_.length_unit) = v;
    } else if (key == "angle") {
      if (EqualsIgnoreCase(value, "deg")) {
        skeleton_.angle_unit = AngleUnit::kDegrees;
      } else if (EqualsIgnoreCase(value, "rad")) {
        skeleton_.angle_unit = AngleUnit::kRadians;
      } else {
        Fail(origin_, line_, "bad units: expected 'deg' or 'rad' for 'angle', got " + Quote(value));
      }
    } else {
      Fail(origin_, line_, "bad units: expected 'mass', 'length' or 'angle', got " + Quote(key));
    }
    ExpectEnd(tokens, value);
  }

  void RootLine(std::string_view key, Tokenizer* tokens) {
    RootSpec& root = skeleton_.root;
    if (key == "order") {
      if (root_has_order_) Fail(origin_, line_, "duplicate 'order' in :root");
      root_has_order_ = true;
      std::string_view tok;
      while (tokens->Next(&tok)) {
        Dof dof;
        if (!ParseDofToken(tok, &dof) || dof == Dof::kL) {
          Fail(origin_, line_, "unknown root channel " + Quote(tok) +
                                   " in 'order' (expected TX TY TZ RX RY RZ)");
        }
        for (Dof d : root.order) {
          if (d == dof) Fail(origin_, line_, "duplicate root channel " + Quote(tok) + " in 'order'");
        }
        root.order.push_back(dof);
      }
      if (root.order.empty()) Fail(origin_, line_, "expected at least one channel after 'order'");
    } else if (key == "axis") {
      std::string_view tok;
      if (!tokens->Next(&tok) || !ParseAxisOrder(tok, &root.axis)) {
        Fail(origin_, line_, "expected a rotation order such as XYZ after 'axis'");
      }
      ExpectEnd(tokens, tok);
    } else if (key == "position") {
      Numbers(tokens, "position", 3, root.position.data());
    } else if (key == "orientation") {
      Numbers(tokens, "orientation", 3, root.orientation_rad.data());
    } else {
      Fail(origin_, line_, "unknown :root field " + Quote(key) +
                               " (expected order, axis, position or orientation)");
    }
  }

  void BonedataLine(std::string_view line, std::string_view key, Tokenizer* tokens) {
    if (!in_bone_) {
      if (key != "begin") Fail(origin_, line_, "expected 'begin' of a bone block, got " + Quote(key));
      ExpectEnd(tokens, key);
      in_bone_ = true;
      open_ = OpenBone();
      open_.bone.line = line_;
      return;
    }
    // a limits continuation line: "(-70.0 70.0)"
    double probe = 0.0;
    const std::string_view trimmed = Tokenizer(line, false).Rest();
    if (open_.has_limits && (trimmed[0] == '(' || ParseDouble(key, &probe, true))) {
      Tokenizer again(line, true);
      LimitPairs(&again);
      return;
    }
    CheckLimitsComplete();
    Bone& bone = open_.bone;
    auto once = [&](bool* seen) {
      if (*seen) Fail(origin_, line_, "duplicate '" + std::string(key) + "' in the bone block begun at line " +
                                          std::to_string(bone.line));
      *seen = true;
    };
    if (key == "end") {
      ExpectEnd(tokens, key);
      FinishBone();
    } else if (key == "begin") {
      Fail(origin_, line_, "expected 'end' of the bone block begun at line " + std::to_string(bone.line) +
                               " before the next 'begin'");
    } else if (key == "id") {
      once(&open_.has_id);
      std::string_view tok;
      if (!tokens->Next(&tok) || !ParseInt(tok, &bone.id)) {
        Fail(origin_, line_, "expected a non-negative integer after 'id'");
      }
      ExpectEnd(tokens, tok);
    } else if (key == "name") {
      once(&open_.has_name);
      std::string_view tok;
      if (!tokens->Next(&tok)) Fail(origin_, line_, "expected a bone name after 'name'");
      ExpectEnd(tokens, tok);
      if (tok == "root") Fail(origin_, line_, "the bone name 'root' is reserved for the root");
      const auto it = name_to_index_.find(std::string(tok));
      if (it != name_to_index_.end()) {
        Fail(origin_, line_, "duplicate bone name " + Quote(tok) + " (first defined in the block at line " +
                                 std::to_string(skeleton_.bones[it->second].line) + ")");
      }
      bone.name = std::string(tok);
    } else if (key == "direction") {
      once(&open_.has_direction);
      Numbers(tokens, "direction", 3, bone.direction.data());
    } else if (key == "length") {
      once(&open_.has_length);
      Numbers(tokens, "length", 1, &bone.length);
      if (bone.length < 0.0) Fail(origin_, line_, "expected 'length' >= 0, got " + std::to_string(bone.length));
    } else if (key == "axis") {
      once(&open_.has_axis);
      std::string_view tok;
      double angles[3];
      for (int i = 0; i < 3; ++i) {
        if (!tokens->Next(&tok)) Fail(origin_, line_, "expected 3 angles and a rotation order after 'axis'");
        angles[i] = Number(tok, "axis");
      }
      if (!tokens->Next(&tok) || !ParseAxisOrder(tok, &bone.axis_order)) {
        Fail(origin_, line_, "expected a rotation order such as XYZ after the 3 'axis' angles");
      }
      ExpectEnd(tokens, tok);
      bone.axis_rad = Eigen::Vector3d(angles[0], angles[1], angles[2]);
    } else if (key == "dof") {
      once(&open_.has_dof);
      std::string_view tok;
      while (tokens->Next(&tok)) {
        Dof dof;
        if (!ParseDofToken(tok, &dof)) {
          Fail(origin_, line_, "unknown dof " + Quote(tok) + " (expected rx, ry, rz, tx, ty, tz or l)");
        }
        for (Dof d : bone.dofs) {
          if (d == dof) Fail(origin_, line_, "duplicate dof " + Quote(tok));
        }
        bone.dofs.push_back(dof);
      }
      if (bone.dofs.empty()) Fail(origin_, line_, "expected at least one dof after 'dof'");
    } else if (key == "limits") {
      once(&open_.has_limits);
      if (!open_.has_dof) Fail(origin_, line_, "expected 'dof' before 'limits'");
      limits_line_ = line_;
      LimitPairs(tokens);
    } else if (key == "bodymass" || key == "cofmass") {
      double unused = 0.0;
      Numbers(tokens, key == "bodymass" ? "bodymass" : "cofmass", 1, &unused);
    } else {
      Fail(origin_, line_, "unknown bone field " + Quote(key) +
                               " (expected id, name, direction, length, axis, dof, limits or end)");
    }
  }

  // Reads "(min max)" pairs from the rest of a limits line.
  void LimitPairs(Tokenizer* tokens) {
    Bone& bone = open_.bone;
    std::string_view lo;
    std::string_view hi;
    int pairs_on_line = 0;
    while (tokens->Next(&lo)) {
      if (!tokens->Next(&hi)) Fail(origin_, line_, "expected a (min max) pair in 'limits', got one value");
      if (bone.limits.size() == bone.dofs.size()) {
        Fail(origin_, line_, "expected " + std::to_string(bone.dofs.size()) +
                                 " limit pairs (one per dof), got more");
      }
      const double a = Number(lo, "limits", true);
      const double b = Number(hi, "limits", true);
      if (a > b) Fail(origin_, line_, "expected min <= max in 'limits', got (" + std::string(lo) + " " +
                                          std::string(hi) + ")");
      bone.limits.emplace_back(a, b);
      ++pairs_on_line;
    }
    if (pairs_on_line == 0) Fail(origin_, line_, "expected a (min max) pair in 'limits'");
  }

  void CheckLimitsComplete() const {
    const Bone& bone = open_.bone;
    if (open_.has_limits && bone.limits.size() != bone.dofs.size()) {
      Fail(origin_, line_, "expected " + std::to_string(bone.dofs.size()) +
                               " limit pairs (one per dof) after 'limits' at line " +
                               std::to_string(limits_line_) + ", got " + std::to_string(bone.limits.size()));
    }
  }

  void FinishBone() {
    Bone& bone = open_.bone;
    const char* missing = !open_.has_name        ? "name"
                          : !open_.has_direction ? "direction"
                          : !open_.has_length    ? "length"
                                                 : nullptr;
    if (missing) {
      Fail(origin_, line_, std::string("expected '") + missing + "' in the bone block begun at line " +
                               std::to_string(bone.line));
    }
    // Acclaim directions are unit vectors; a zero one is only meaningful for a zero length. stableNorm: a
    // direction like (1e200, 1e200, 0) overflowed norm() to inf and became the zero vector (fuzz finding)
    const double norm = bone.direction.stableNorm();
    if (norm > 0.0) {
      bone.direction /= norm;
    } else if (bone.length != 0.0) {
      Fail(origin_, line_, "expected a non-zero 'direction' for bone " + Quote(bone.name) +
                               " of non-zero length");
    }
    name_to_index_.emplace(bone.name, static_cast<int>(skeleton_.bones.size()));
    skeleton_.bones.push_back(std::move(bone));
    parent_line_.push_back(0);
    in_bone_ = false;
  }

  int Lookup(std::string_view name) const {
    const auto it = name_to_index_.find(std::string(name));
    return it == name_to_index_.end() ? -1 : it->second;
  }

  void HierarchyLine(std::string_view first, Tokenizer* tokens) {
    if (hierarchy_ended_) Fail(origin_, line_, "expected a ':' section after the end of :hierarchy, got " + Quote(first));
    if (!hierarchy_begun_) {
      if (first != "begin") Fail(origin_, line_, "expected 'begin' after :hierarchy, got " + Quote(first));
      ExpectEnd(tokens, first);
      hierarchy_begun_ = true;
      return;
    }
    if (first == "end") {
      ExpectEnd(tokens, first);
      hierarchy_ended_ = true;
      FinishHierarchy();
      return;
    }
    const bool parent_is_root = first == "root";
    const int parent = parent_is_root ? -1 : Lookup(first);
    if (!parent_is_root && parent < 0) {
      Fail(origin_, line_, "unknown bone " + Quote(first) + " in :hierarchy (expected 'root' or a bone of :bonedata)");
    }
    std::string_view child_name;
    int n_children = 0;
    while (tokens->Next(&child_name)) {
      if (child_name == "root") Fail(origin_, line_, "expected a bone, got 'root' as a child in :hierarchy");
      const int child = Lookup(child_name);
      if (child < 0) {
        Fail(origin_, line_, "unknown bone " + Quote(child_name) + " in :hierarchy (expected a bone of :bonedata)");
      }
      Bone& c = skeleton_.bones[child];
      if (parent_line_[child] != 0) {
        Fail(origin_, line_, "bone " + Quote(child_name) + " already has a parent (line " +
                                 std::to_string(parent_line_[child]) + ")");
      }
      if (child == parent) Fail(origin_, line_, "cyclic hierarchy: bone " + Quote(child_name) + " is its own parent");
      c.parent = parent;
      parent_line_[child] = line_;
      if (parent_is_root) {
        skeleton_.root_children.push_back(child);
      } else {
        skeleton_.bones[parent].children.push_back(child);
      }
      ++n_children;
    }
    if (n_children == 0) Fail(origin_, line_, "expected at least one child after " + Quote(first) + " in :hierarchy");
  }

  // Every bone must hang from the root through a chain of parents, without cycles.
  void FinishHierarchy() {
    std::vector<Bone>& bones = skeleton_.bones;
    std::vector<int>& order = skeleton_.topological_order;
    std::vector<char> reached(bones.size(), 0);
    order = skeleton_.root_children;
    for (int b : order) reached[b] = 1;
    for (std::size_t i = 0; i < order.size(); ++i) {
      for (int c : bones[order[i]].children) {
        reached[c] = 1;
        order.push_back(c);
      }
    }
    for (std::size_t b = 0; b < bones.size(); ++b) {
      if (reached[b]) continue;
      if (parent_line_[b] == 0) {
        Fail(origin_, line_, "bone " + Quote(bones[b].name) + " (block at line " + std::to_string(bones[b].line) +
                                 ") is not reachable from root: it has no parent in :hierarchy");
      }
      // not reached but has a parent: the chain of parents must loop
      std::string chain = bones[b].name;
      std::vector<char> on_chain(bones.size(), 0);
      int at = static_cast<int>(b);
      on_chain[at] = 1;
      int closing_line = 0;
      while (true) {
        const int p = bones[at].parent;
        if (p < 0) {
          Fail(origin_, line_, "bone " + Quote(bones[b].name) + " is not reachable from root: its ancestor " +
                                   Quote(bones[at].name) + " has no parent in :hierarchy");
        }
        chain += " <- " + bones[p].name;
        if (on_chain[p]) {
          closing_line = parent_line_[at];
          break;
        }
        on_chain[p] = 1;
        at = p;
      }
      Fail(origin_, closing_line, "cyclic hierarchy: " + chain + " (expected every bone to hang from root)");
    }
  }

  // Angles are read in :units angle (which may come after :root in a file); convert them once.
  void ConvertAngles() {
    const double k = skeleton_.angle_unit == AngleUnit::kDegrees ? kPi / 180.0 : 1.0;
    skeleton_.root.orientation_rad *= k;
    for (Bone& bone : skeleton_.bones) {
      bone.axis_rad *= k;
      for (std::size_t i = 0; i < bone.limits.size(); ++i) {
        if (IsRotation(bone.dofs[i])) {
          bone.limits[i].first *= k;
          bone.limits[i].second *= k;
        }
      }
    }
  }

  LineScanner scanner_;
  const std::string& origin_;
  Skeleton skeleton_;
  Section section_ = Section::kNone;
  int line_ = 0;
  bool seen_units_ = false, seen_root_ = false, seen_bonedata_ = false, seen_hierarchy_ = false;
  bool root_has_order_ = false;
  int root_line_ = 0;
  bool in_bone_ = false;
  OpenBone open_;
  int limits_line_ = 0;
  std::unordered_map<std::string, int> name_to_index_;
  std::vector<int> parent_line_;  // [bone], line of its :hierarchy entry, 0 = none yet
  bool hierarchy_begun_ = false, hierarchy_ended_ = false;
  int hierarchy_line_ = 0;
};

}  // namespace

Skeleton ParseAsfString(std::string_view text, const std::string& origin_name) {
  return AsfParser(text, origin_name).Parse();
}

Skeleton ParseAsf(const std::string& path) {
  const std::string text = ReadFileToString(path);
  return ParseAsfString(text, path);
}

}  // namespace gaitsynth::train
