#pragma once
// The standard benchmark sequences by name, so `gvio bench --root DIR --datasets euroc,viode`
// finds a user's downloads: EuRoC's 11, VIODE's 12 bags, the 4Seasons recordings of the
// paper's table (Old Town x4, City Loop x3; the other environments by name) and TUM-VI's
// six rooms (the sequences whose mocap covers the whole trajectory).
#include <string>
#include <vector>

namespace gvio {

struct CatalogEntry {
  std::string group;  // "EuRoC" | "VIODE" | "4Seasons" | "TUM-VI" | "" (a plain path)
  std::string name;   // "MH_01_easy", "city_day/0_none", "oldtown_2020-10-08_11-53-41", "room1"
  std::string label;  // the paper's column name: "MH01", "cd-n", "ot1", "room1"
  std::string path;   // the resolved dataset path ("" when not found)
};

// Every sequence gvio knows by name, in the paper's table order (EuRoC, VIODE, 4Seasons),
// then the remaining 4Seasons recordings and the TUM-VI rooms.
const std::vector<CatalogEntry>& knownSequences();

// Expands each spec: a group ("euroc", "viode", "4seasons" = the paper's seven, "tumvi",
// "paper" = EuRoC + VIODE + 4Seasons), a sequence name or label ("MH_01_easy", "MH01",
// "city_day/0_none", "cd-n", "room1"), or an existing path (kept as is, group ""). Names are
// looked up under `root` in the usual download layouts (e.g. ROOT/MH_01_easy,
// ROOT/euroc/MH_01_easy, ROOT/machine_hall/MH_01_easy; ROOT/city_day/0_none.bag,
// ROOT/viode/city_day/0_none.bag; ROOT/oldtown_<date> or ROOT/recording_<date>;
// ROOT/dataset-room1_512_16). Sequences of a group that are not found go to *missing; an
// unknown name throws std::runtime_error listing the groups.
std::vector<CatalogEntry> resolveDatasets(const std::vector<std::string>& specs,
                                          const std::string& root,
                                          std::vector<std::string>* missing);

}  // namespace gvio
