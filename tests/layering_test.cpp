// The layer rule of docs/architecture.md, checked on the source tree: every library file sits
// in a layer folder (include/formpursuit/<layer>/, src/<layer>/), includes only its own layer
// or lower ones, and the components (a header with its .cpp) include each other without loops.
// The layer order comes from CMake's FORMPURSUIT_LAYERS, the one list the build also uses.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"

namespace {

namespace fs = std::filesystem;

/// path (relative to the source root, '/' separated) -> file text.
using SourceTree = std::map<std::string, std::string>;

/// The faces over the library (src only, no public headers): the CLI, the Python module
/// (src/python, docs/python.md) and the MPI module libformpursuit_mpi.so (src/mpi, loaded on
/// demand by batch/launcher). A face may include every library layer but no other face.
const std::vector<std::string>& faces() {
  static const std::vector<std::string> names{"cli", "python", "mpi"};
  return names;
}

bool is_face(const std::string& layer) {
  return std::find(faces().begin(), faces().end(), layer) != faces().end();
}

std::vector<std::string> layer_order() {
  std::vector<std::string> layers;
  std::stringstream list(FORMPURSUIT_LAYERS);
  for (std::string layer; std::getline(list, layer, ',');) layers.push_back(layer);
  // The faces sit on top of every library layer: the executable and the Python module.
  for (const std::string& face : faces()) layers.push_back(face);
  return layers;
}

/// The layer folder of a library path, "" if the file is in none.
std::string layer_of(const std::string& path) {
  static const std::regex re(R"(^(?:include/formpursuit|src)/(\w+)/[^/]+$)");
  std::smatch m;
  return std::regex_match(path, m, re) ? m[1].str() : std::string();
}

/// "layer/name": a header and its implementation form one component.
std::string component_of(const std::string& layer, const std::string& file) {
  return layer + "/" + fs::path(file).stem().string();
}

struct Findings {
  std::vector<std::string> misplaced;  ///< library files outside a known layer folder
  std::vector<std::string> upward;     ///< "file -> include" naming a higher layer
  std::vector<std::string> private_in_public;  ///< public headers including src/ headers
  std::vector<std::string> cycles;     ///< "a -> b -> a"
};

Findings check_layers(const SourceTree& tree, const std::vector<std::string>& layers) {
  std::map<std::string, std::size_t> rank;
  for (std::size_t k = 0; k < layers.size(); ++k) rank[layers[k]] = k;
  Findings f;
  std::map<std::string, std::set<std::string>> edges;
  static const std::regex include_re(R"re(#include "([^"]+)")re");
  for (const auto& [path, text] : tree) {
    const std::string layer = layer_of(path);
    if (layer.empty() || !rank.count(layer)) {
      f.misplaced.push_back(path);
      continue;
    }
    const bool public_header = path.rfind("include/", 0) == 0;
    for (std::sregex_iterator it(text.begin(), text.end(), include_re), end; it != end; ++it) {
      std::string target = (*it)[1].str();
      const bool is_public = target.rfind("formpursuit/", 0) == 0;
      if (is_public) target = target.substr(std::string("formpursuit/").size());
      const auto slash = target.find('/');
      // A bare name ("commands.hpp") is a private header of the same folder.
      const std::string target_layer = slash == std::string::npos ? layer : target.substr(0, slash);
      if (public_header && !is_public) f.private_in_public.push_back(path + " -> " + (*it)[1].str());
      if (!rank.count(target_layer)) {
        f.misplaced.push_back(path + " -> " + (*it)[1].str());
        continue;
      }
      const bool other_face = is_face(target_layer) && target_layer != layer;
      if (rank[target_layer] > rank[layer] || other_face) f.upward.push_back(path + " -> " + (*it)[1].str());
      const std::string from = component_of(layer, path), to = component_of(target_layer, target);
      if (from != to) edges[from].insert(to);
    }
  }
  // Depth-first search for back edges: each one closes a loop of components.
  std::map<std::string, int> state;  // 0 new, 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::function<void(const std::string&)> visit = [&](const std::string& u) {
    state[u] = 1;
    stack.push_back(u);
    for (const std::string& v : edges[u]) {
      if (state[v] == 1) {
        std::string loop;
        for (auto it = std::find(stack.begin(), stack.end(), v); it != stack.end(); ++it) loop += *it + " -> ";
        f.cycles.push_back(loop + v);
      } else if (state[v] == 0) {
        visit(v);
      }
    }
    stack.pop_back();
    state[u] = 2;
  };
  std::vector<std::string> nodes;
  for (const auto& [u, targets] : edges) nodes.push_back(u);
  for (const std::string& u : nodes)
    if (state[u] == 0) visit(u);
  return f;
}

SourceTree read_library_tree() {
  SourceTree tree;
  const fs::path root(FORMPURSUIT_SOURCE_DIR);
  for (const char* dir : {"include/formpursuit", "src"})
    for (const auto& entry : fs::recursive_directory_iterator(root / dir)) {
      if (!entry.is_regular_file()) continue;
      const std::string ext = entry.path().extension().string();
      if (ext != ".hpp" && ext != ".cpp") continue;
      tree[fs::relative(entry.path(), root).generic_string()] = formpursuit::test::slurp(entry.path().string());
    }
  return tree;
}

std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += "\n  " + i;
  return s;
}

TEST(Layering, EveryLibraryFileIsInALayerFolderAndIncludesOnlyLowerLayers) {
  const SourceTree tree = read_library_tree();
  ASSERT_GT(tree.size(), 40u) << "the source tree was not found at " << FORMPURSUIT_SOURCE_DIR;
  const Findings f = check_layers(tree, layer_order());
  EXPECT_TRUE(f.misplaced.empty()) << "files outside the layer folders of docs/architecture.md:" << joined(f.misplaced);
  EXPECT_TRUE(f.upward.empty()) << "includes of a higher layer:" << joined(f.upward);
  EXPECT_TRUE(f.private_in_public.empty()) << "public headers including private ones:" << joined(f.private_in_public);
  EXPECT_TRUE(f.cycles.empty()) << "include loops between components:" << joined(f.cycles);
}

TEST(Layering, EveryLayerHasAFolderInBothTrees) {
  const fs::path root(FORMPURSUIT_SOURCE_DIR);
  for (const std::string& layer : layer_order()) {
    if (is_face(layer)) continue;  // the faces have no public headers
    EXPECT_TRUE(fs::is_directory(root / "include/formpursuit" / layer)) << layer;
    EXPECT_TRUE(fs::is_directory(root / "src" / layer)) << layer;
  }
}

// The checker itself must be able to fail: a synthetic tree with each kind of violation.
TEST(Layering, CheckerFindsUpwardIncludesLoopsAndStrayFiles) {
  const std::vector<std::string> layers{"core", "model", "run", "cli", "python"};
  SourceTree tree;
  tree["include/formpursuit/core/a.hpp"] = "#include \"formpursuit/model/b.hpp\"\n";  // upward
  tree["include/formpursuit/model/b.hpp"] = "#include \"formpursuit/core/a.hpp\"\n";
  tree["src/run/c.cpp"] = "#include \"formpursuit/run/d.hpp\"\n#include \"formpursuit/core/a.hpp\"\n";
  tree["include/formpursuit/run/d.hpp"] = "#include \"run/private.hpp\"\n";          // private in public
  tree["src/run/private.hpp"] = "#include \"formpursuit/run/c.hpp\"\n";              // loop c -> d -> private -> c
  tree["src/stray.cpp"] = "";                                                          // outside a layer
  tree["src/cli/main.cpp"] = "#include \"formpursuit/run/d.hpp\"\n";                       // a face on the library: fine
  tree["src/python/module.cpp"] = "#include \"cli/commands.hpp\"\n";                      // a face on another face
  const Findings f = check_layers(tree, layers);
  EXPECT_EQ(f.upward, (std::vector<std::string>{"include/formpursuit/core/a.hpp -> formpursuit/model/b.hpp",
                                                "src/python/module.cpp -> cli/commands.hpp"}));
  EXPECT_EQ(f.private_in_public, std::vector<std::string>{"include/formpursuit/run/d.hpp -> run/private.hpp"});
  EXPECT_EQ(f.misplaced, std::vector<std::string>{"src/stray.cpp"});
  ASSERT_EQ(f.cycles.size(), 2u);  // core/a <-> model/b, and run/c -> run/d -> run/private -> run/c
  EXPECT_NE(std::find(f.cycles.begin(), f.cycles.end(), "core/a -> model/b -> core/a"), f.cycles.end());
}

}  // namespace
