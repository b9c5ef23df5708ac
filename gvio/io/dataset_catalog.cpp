#include "gvio/io/dataset_catalog.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

namespace gvio {

namespace fs = std::filesystem;

namespace {

std::vector<CatalogEntry> build() {
  std::vector<CatalogEntry> v;
  for (const char* n : {"MH_01_easy", "MH_02_easy", "MH_03_medium", "MH_04_difficult", "MH_05_difficult",
                        "V1_01_easy", "V1_02_medium", "V1_03_difficult", "V2_01_easy", "V2_02_medium",
                        "V2_03_difficult"}) {
    const std::string s(n);
    v.push_back({"EuRoC", s, s.substr(0, 2) + s.substr(3, 2), ""});  // MH_01_easy -> MH01
  }
  for (const auto& [env, ab] : {std::pair{"city_day", "cd"}, {"city_night", "cn"}, {"parking_lot", "pl"}})
    for (const auto& [lvl, l] : {std::pair{"0_none", "n"}, {"1_low", "l"}, {"2_mid", "m"}, {"3_high", "h"}})
      v.push_back({"VIODE", std::string(env) + "/" + lvl, std::string(ab) + "-" + l, ""});
  // The paper's Old Town (ot1-4) and City Loop (cl1-3), in recording order (DM-VIO's list).
  int i = 0;
  for (const char* d : {"2020-10-08_11-53-41", "2021-01-07_10-49-45", "2021-02-25_12-34-08", "2021-05-10_21-32-00"})
    v.push_back({"4Seasons", std::string("oldtown_") + d, "ot" + std::to_string(++i), ""});
  i = 0;
  for (const char* d : {"2020-12-22_11-33-15", "2021-01-07_14-36-17", "2021-02-25_11-09-49"})
    v.push_back({"4Seasons", std::string("city_") + d, "cl" + std::to_string(++i), ""});
  for (const char* n : {"office_2020-03-24_17-36-22", "office_2020-03-24_17-45-31", "office_2020-04-07_10-20-32",
                        "office_2020-06-12_10-10-57", "office_2021-01-07_12-04-03", "office_2021-02-25_13-51-57",
                        "neighbor_2020-03-26_13-32-55", "neighbor_2020-10-07_14-47-51", "neighbor_2020-10-07_14-53-52",
                        "neighbor_2020-12-22_11-54-24", "neighbor_2021-02-25_13-25-15", "neighbor_2021-05-10_18-02-12",
                        "neighbor_2021-05-10_18-32-32", "business_2020-10-08_09-30-57", "business_2021-01-07_13-12-23",
                        "business_2021-02-25_14-16-43", "country_2020-04-07_11-33-45", "country_2020-06-12_11-26-43",
                        "country_2020-10-08_09-57-28", "country_2021-01-07_13-30-07", "parking_2020-12-22_12-04-35",
                        "parking_2021-02-25_13-39-06", "parking_2021-05-10_19-15-19"})
    v.push_back({"4Seasons+", n, n, ""});
  for (int r = 1; r <= 6; ++r) v.push_back({"TUM-VI", "room" + std::to_string(r), "room" + std::to_string(r), ""});
  return v;
}

std::string findUnder(const CatalogEntry& e, const fs::path& root) {
  std::vector<fs::path> c;
  if (e.group == "EuRoC") {
    for (const char* sub : {"", "euroc", "EuRoC", "machine_hall", "vicon_room1", "vicon_room2"})
      c.push_back(root / sub / e.name);
  } else if (e.group == "VIODE") {
    for (const char* sub : {"", "viode", "VIODE"}) c.push_back(root / sub / (e.name + ".bag"));
  } else if (e.group == "4Seasons" || e.group == "4Seasons+") {
    const std::string date = e.name.substr(e.name.find('_') + 1);
    for (const char* sub : {"", "4seasons", "4Seasons"})
      for (const std::string& n : {e.name, "recording_" + date}) c.push_back(root / sub / n);
  } else if (e.group == "TUM-VI") {
    for (const char* sub : {"", "tumvi", "TUM-VI", "tum_vi"})
      for (const std::string& n : {"dataset-" + e.name + "_512_16", e.name}) c.push_back(root / sub / n);
  }
  for (const auto& p : c)
    if (fs::exists(p)) return p.lexically_normal().string();
  return "";
}

}  // namespace

const std::vector<CatalogEntry>& knownSequences() {
  static const std::vector<CatalogEntry> all = build();
  return all;
}

std::vector<CatalogEntry> resolveDatasets(const std::vector<std::string>& specs, const std::string& root,
                                          std::vector<std::string>* missing) {
  std::vector<CatalogEntry> out;
  const auto add = [&](CatalogEntry e, bool required) {
    e.path = root.empty() ? "" : findUnder(e, root);
    if (e.path.empty()) {
      if (missing) missing->push_back(e.group + " " + e.name + " (" + e.label + ")");
      if (!required) return;
    }
    out.push_back(e);
  };
  for (const std::string& spec : specs) {
    std::string low = spec;
    std::transform(low.begin(), low.end(), low.begin(), ::tolower);
    std::vector<std::string> groups;
    if (low == "euroc") groups = {"EuRoC"};
    else if (low == "viode") groups = {"VIODE"};
    else if (low == "4seasons") groups = {"4Seasons"};
    else if (low == "tumvi" || low == "tum-vi") groups = {"TUM-VI"};
    else if (low == "paper") groups = {"EuRoC", "VIODE", "4Seasons"};
    if (!groups.empty()) {
      for (const auto& g : groups)
        for (const auto& e : knownSequences())
          if (e.group == g) add(e, false);
      continue;
    }
    const auto it = std::find_if(knownSequences().begin(), knownSequences().end(), [&](const CatalogEntry& e) {
      return e.name == spec || e.label == spec;
    });
    if (it != knownSequences().end()) {
      CatalogEntry e = *it;
      if (e.group == "4Seasons+") e.group = "4Seasons";
      add(e, false);
      continue;
    }
    // A path as given, else any name under --root (ROOT/a for `--datasets a`).
    std::string path;
    if (fs::exists(spec)) path = spec;
    else if (!root.empty() && fs::exists(fs::path(root) / spec)) path = (fs::path(root) / spec).string();
    if (!path.empty()) {
      CatalogEntry e{"", spec, fs::path(path).filename().string(), path};
      if (e.label.empty()) e.label = fs::path(path).parent_path().filename().string();
      out.push_back(e);
      continue;
    }
    throw std::runtime_error("--datasets: '" + spec + "' is neither a path" +
                             (root.empty() ? "" : " (as given or under --root " + root + ")") +
                             " nor a known sequence; "
                             "groups: euroc, viode, 4seasons, tumvi, paper; names like MH_01_easy (MH01), "
                             "city_day/0_none (cd-n), oldtown_2020-10-08_11-53-41 (ot1), room1");
  }
  for (auto& e : out)
    if (e.group == "4Seasons+") e.group = "4Seasons";
  return out;
}

}  // namespace gvio
