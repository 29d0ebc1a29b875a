// The model file: round trips of every kind are exact, files of format
// version 1 (qdmp 0.1) still load, every malformed file is an InvalidArgument
// naming the field, and saving is atomic.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

#include "helpers.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/io/model_json.hpp"

using namespace qdmp;
using Json = nlohmann::json;

namespace {

Modulation tau_stop() {
  Modulation m;
  m.stop = Stop::Tau;
  m.stop_gain = 50.0;
  m.coupling = Coupling::Spatial;
  m.coupling_gain = 2.0;
  m.rotation_weight = 0.25;
  return m;
}

struct Models {
  PositionDMP position{12, Gains{25.0, 6.0, kDefaultAlphaX}};
  OrientationDMP orientation{12, Gains{30.0, 7.5, kDefaultAlphaX}, Formulation::Ude, LinearGate::Phase};
  CartesianDMP cartesian{12, Gains{}, Formulation::Error};
  Models() {
    const Demo d = kinesthetic_demo();
    position.fit(d.t, d.y);
    orientation.fit(d.t, d.q);
    cartesian.fit(d.t, d.y, d.q);
    orientation.set_modulation(tau_stop());
    cartesian.set_modulation(tau_stop());
  }
};

std::string temp_dir() {
  char dir[] = "/tmp/qdmp-test-XXXXXX";
  return mkdtemp(dir);
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST(ModelJson, RoundTripsOfEveryKindRollOutBitForBit) {
  Models m;
  const PositionDMP p = std::get<PositionDMP>(dmp_from_json(to_json(m.position)));
  const OrientationDMP o = std::get<OrientationDMP>(dmp_from_json(to_json(m.orientation)));
  const CartesianDMP c = std::get<CartesianDMP>(dmp_from_json(to_json(m.cartesian)));
  EXPECT_EQ(to_json(p), to_json(m.position));
  EXPECT_EQ(to_json(o), to_json(m.orientation));
  EXPECT_EQ(to_json(c), to_json(m.cartesian));
  EXPECT_EQ(c.modulation().rotation_weight, 0.25);
  EXPECT_EQ(o.modulation().stop, Stop::Tau);
  PositionDMP p2 = p;
  OrientationDMP o2 = o;
  CartesianDMP c2 = c;
  EXPECT_TRUE((p2.rollout(1e-3).y.array() == m.position.rollout(1e-3).y.array()).all());
  EXPECT_TRUE((o2.rollout(1e-3).q.array() == m.orientation.rollout(1e-3).q.array()).all());
  const CartesianTrajectory a = c2.rollout(1e-3), b = m.cartesian.rollout(1e-3);
  EXPECT_TRUE((a.q.array() == b.q.array()).all() && (a.y.array() == b.y.array()).all());
}

TEST(ModelJson, FilesOfFormatVersion1StillLoad) {
  const std::string folder = std::string(QDMP_TEST_DATA) + "/format_v1/";
  const AnyDMP o = load_model(folder + "orientation.json");
  const AnyDMP p = load_model(folder + "position.json");
  const AnyDMP c = load_model(folder + "cartesian.json");
  ASSERT_TRUE(std::holds_alternative<OrientationDMP>(o));
  ASSERT_TRUE(std::holds_alternative<PositionDMP>(p));
  ASSERT_TRUE(std::holds_alternative<CartesianDMP>(c));
  const OrientationDMP& od = std::get<OrientationDMP>(o);
  EXPECT_EQ(od.model().formulation, Formulation::Ude);
  EXPECT_EQ(od.model().gate, LinearGate::Phase);
  EXPECT_EQ(od.model().n_kernels, 12);
  EXPECT_EQ(od.modulation().stop, Stop::Tau);
  EXPECT_EQ(std::get<PositionDMP>(p).modulation().coupling, Coupling::Spatial);
  EXPECT_EQ(std::get<CartesianDMP>(c).modulation().rotation_weight, 1.0);  // the default where v1 had none
  EXPECT_THROW(load_model_as<PositionDMP>(folder + "orientation.json"), InvalidArgument);
}

TEST(ModelJson, FilesOfFormatVersion2StillLoadWithoutE0) {
  const std::string folder = std::string(QDMP_TEST_DATA) + "/format_v2/";
  const OrientationDMP o = load_model_as<OrientationDMP>(folder + "orientation.json");
  EXPECT_EQ(o.model().formulation, Formulation::Error);
  EXPECT_TRUE((o.model().e0.array() == quat::error(o.model().goal, o.model().q0).array()).all());
  EXPECT_NO_THROW(load_model_as<PositionDMP>(folder + "position.json"));
  EXPECT_NO_THROW(load_model_as<CartesianDMP>(folder + "cartesian.json"));
  Json doc = Json::parse(read_model_file(folder + "orientation.json"));
  doc["e0"] = Json::array({0.0, 0.0, 0.0});
  try {
    dmp_from_json(doc.dump(), "v2.json");
    FAIL() << "a version-2 file with e0 was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'e0' is not a field of format version 2"), std::string::npos) << e.what();
  }
}

TEST(ModelJson, FilesOfFormatVersion4StillLoadWithoutTheWriter) {
  const std::string folder = std::string(QDMP_TEST_DATA) + "/format_v4/";
  const PositionDMP p = load_model_as<PositionDMP>(folder + "position.json");
  EXPECT_EQ(p.integrator(), Integrator::SemiImplicitEuler);
  EXPECT_NO_THROW(load_model_as<OrientationDMP>(folder + "orientation.json"));
  EXPECT_NO_THROW(load_model_as<CartesianDMP>(folder + "cartesian.json"));
  Json doc = Json::parse(read_model_file(folder + "orientation.json"));
  doc["writer"] = "qdmp 0.2.0";
  try {
    dmp_from_json(doc.dump(), "v4.json");
    FAIL() << "a version-4 file with a writer was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'writer' is not a field of format version 4"), std::string::npos) << e.what();
  }
}

TEST(ModelJson, AFileRecordsItsWriter) {
  Models m;
  Json doc = Json::parse(to_json(m.orientation));
  EXPECT_EQ(doc["writer"], std::string("qdmp ") + kVersion);
  for (const Json& bad : {Json(3), Json(""), Json(nullptr)}) {
    doc["writer"] = bad;
    EXPECT_THROW(dmp_from_json(doc.dump(), "m.json"), InvalidArgument) << bad.dump();
  }
  doc.erase("writer");
  EXPECT_THROW(dmp_from_json(doc.dump(), "m.json"), InvalidArgument);
}

TEST(ModelJson, LoadingAsTheWrongKindNamesBothKinds) {
  Models m;
  const std::string path = testing::TempDir() + "/qdmp_kind.json";
  save_model(m.orientation, path);
  try {
    load_model_as<PositionDMP>(path);
    FAIL() << "an orientation model loaded as a position DMP";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("holds a model of kind orientation, not of the kind asked for, position"),
              std::string::npos) << e.what();
  }
}

TEST(ModelJson, MalformedFilesNameTheField) {
  Models m;
  const Json good = Json::parse(to_json(m.orientation));
  const std::vector<std::pair<std::function<void(Json&)>, std::string>> cases = {
      {[](Json& d) { d["version"] = 99; }, "unknown format version 99"},
      {[](Json& d) { d["version"] = "1"; }, "unknown format version"},
      {[](Json& d) { d["format"] = "pickle"; }, "not a qdmp model"},
      {[](Json& d) { d.erase("weights"); }, "missing field 'weights'"},
      {[](Json& d) { d["weights"] = Json::array({Json::array({1.0, 2.0})}); }, "'weights' must be an array of shape (12, 3)"},
      {[](Json& d) { d["weights"][3][1] = "x"; }, "'weights' must be a number"},
      {[](Json& d) { d["q0"] = Json::array({1.0, 0.0, 0.0}); }, "'q0' must have 4 entries"},
      {[](Json& d) { d["q0"] = Json::array({3.0, 0.0, 0.0, 0.0}); }, "q0: is not a unit quaternion"},
      {[](Json& d) { d["tau"] = -1.0; }, "'tau' must be > 0"},
      {[](Json& d) { d["n_kernels"] = 1000000000; }, "'n_kernels' must be in 1..2000"},
      {[](Json& d) { d["n_kernels"] = 12.5; }, "'n_kernels' must be an integer"},
      {[](Json& d) { d["n_kernels"] = 18446744073709551615ull; }, "'n_kernels' must be in"},
      {[](Json& d) { d["kind"] = "spline"; }, "'kind' must be one of"},
      {[](Json& d) { d["formulation"] = 3; }, "'formulation' must be one of"},
      {[](Json& d) { d["stop"] = "brake"; }, "'stop' must be one of"},
      {[](Json& d) { d["alpha_z"] = true; }, "'alpha_z' must be a number"},
      {[](Json& d) { d["stop_gain"] = -1.0; }, "'stop_gain' must be >= 0"},
      {[](Json& d) { d["scaled"] = Json::array({1, 0, 1}); }, "'scaled' must be an array of 3 booleans"},
      {[](Json& d) { d["colour"] = "red"; }, "unknown field 'colour'"},
  };
  for (const auto& [change, message] : cases) {
    Json d = good;
    change(d);
    try {
      dmp_from_json(d.dump(), "m.json");
      ADD_FAILURE() << "accepted: " << message;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("m.json", 0), 0u) << e.what();
    }
  }
}

TEST(ModelJson, TextThatIsNoModelIsRejected) {
  for (const std::string& text :
       {std::string(""), std::string("{"), std::string("[1, 2]"), std::string("null"), std::string("\x89PNG\r\n"),
        std::string("{\"format\": \"qdmp-model\", \"version\": 1, \"kind\": \"orientation\"}"),
        std::string(100000, '[') + std::string(100000, ']'), std::string("{\"a\": ") + std::string(50, '{')}) {
    EXPECT_THROW(dmp_from_json(text), InvalidArgument) << text.substr(0, 40);
  }
}

// A field given twice, at the top or inside a part of a Cartesian model, is
// refused with its name (JSON would keep the last one silently); the same
// key in two different objects is not a repeat.
TEST(ModelJson, AFieldGivenTwiceIsRefused) {
  Models m;
  for (const std::string& text : {to_json(m.orientation), to_json(m.cartesian)}) {
    for (const std::string& key : {std::string("\"tau\":"), std::string("\"weights\":")}) {
      std::string twice = text;
      const size_t at = twice.find(key);
      ASSERT_NE(at, std::string::npos) << key;
      twice.insert(at, key + " 1, ");
      try {
        dmp_from_json(twice, "m.json");
        ADD_FAILURE() << key << " twice accepted";
      } catch (const InvalidArgument& e) {
        EXPECT_NE(std::string(e.what()).find("m.json: has the field '" + key.substr(1, key.size() - 3) + "' twice"),
                  std::string::npos)
            << e.what();
      }
    }
    EXPECT_NO_THROW(dmp_from_json(text));
  }
}

TEST(ModelJson, SaveIsAtomicKeepsPermissionsAndFollowsLinks) {
  Models m;
  const std::string dir = temp_dir(), path = dir + "/model.json", link = dir + "/link.json";
  save_model(m.orientation, path);
  EXPECT_EQ(read(path), to_json(m.orientation));
  ASSERT_EQ(chmod(path.c_str(), 0640), 0);
  ASSERT_EQ(symlink("model.json", link.c_str()), 0);
  save_model(m.cartesian, link);
  struct stat info;
  ASSERT_EQ(lstat(link.c_str(), &info), 0);
  EXPECT_TRUE(S_ISLNK(info.st_mode));
  ASSERT_EQ(stat(path.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0640u);
  EXPECT_EQ(read(path), to_json(m.cartesian));
  EXPECT_THROW(save_model(m.orientation, dir + "/missing/model.json"), FileError);
  EXPECT_THROW(load_model(dir + "/missing.json"), FileError);
  // Nothing but the two files is left behind.
  int entries = 0;
  for (const char* name : {"model.json", "link.json"}) entries += access((dir + "/" + name).c_str(), F_OK) == 0;
  EXPECT_EQ(entries, 2);
  EXPECT_EQ(std::system(("test -z \"$(ls -A " + dir + " | grep -v -x -e model.json -e link.json)\"").c_str()), 0);
  std::remove(link.c_str());
  std::remove(path.c_str());
  rmdir(dir.c_str());
}
