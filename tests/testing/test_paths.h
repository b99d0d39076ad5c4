// Locations of shared test data. Tests read the object meshes from ../shared
// (never copied into the repo); NGF_SHARED_DIR in the environment overrides the
// path configured at build time.
#ifndef NGF_TESTS_TESTING_TEST_PATHS_H_
#define NGF_TESTS_TESTING_TEST_PATHS_H_

#include <string>

namespace ngf::testing {

// The shared/ folder (contains data/objects/objects.json).
std::string SharedDir();
// shared/data/objects
std::string ObjectsDir();
// tests/data of the source tree (small fixtures committed with the tests).
std::string TestDataDir();
// A fresh, empty temporary directory unique to the calling test.
std::string MakeTempDir();
// Whole-file helpers for tests that craft or inspect raw bytes ("" if unreadable).
std::string ReadFileBytes(const std::string& path);
void WriteFileBytes(const std::string& path, const std::string& data);

}  // namespace ngf::testing

#endif  // NGF_TESTS_TESTING_TEST_PATHS_H_
