// Tests of the Store's SQLite layer (orchestrator/store/sqlite.hpp): statements kept prepared
// between uses are reused, start clean, are bounded, and go with their connection.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "../../orchestrator/store/sqlite.hpp"

namespace rheo::sql {
namespace {

namespace fs = std::filesystem;

Connection open_file(const fs::path& path) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  return Connection(db);
}

int statements_of(sqlite3* db) {
  int count = 0;
  for (sqlite3_stmt* s = sqlite3_next_stmt(db, nullptr); s; s = sqlite3_next_stmt(db, s)) ++count;
  return count;
}

/// Open descriptors of this process on PATH.
int descriptors_on(const fs::path& path) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    if (fs::read_symlink(entry.path(), ec) == path) ++count;
  }
  return count;
}

class KeptStatements : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = fs::temp_directory_path() /
            ("rheo-kept-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".db");
    fs::remove(path_);
  }
  void TearDown() override { fs::remove(path_); }
  fs::path path_;
};

TEST_F(KeptStatements, AreReusedWithTheirBindingsCleared) {
  Connection db = open_file(path_);
  sqlite3_stmt* first = nullptr;
  {
    Statement s(db.get(), kKeepPrepared, "SELECT ?1");
    s.bind(1, std::int64_t{42});
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.int64(0), 42);
    first = s.handle();
  }  // mid-result: reset when given back
  Statement again(db.get(), kKeepPrepared, "SELECT ?1");
  EXPECT_EQ(again.handle(), first);
  ASSERT_TRUE(again.step());
  EXPECT_TRUE(again.is_null(0));  // not the 42 of the last use

  // A second one of the same text while the first is in use is another statement; a statement
  // not kept is never handed out again.
  Statement both(db.get(), kKeepPrepared, "SELECT ?1");
  EXPECT_NE(both.handle(), first);
  { Statement plain(db.get(), "SELECT 7"); }
  EXPECT_EQ(statements_of(db.get()), 2);  // again, both: the plain one was finalized
}

TEST_F(KeptStatements, AreBoundedPerConnection) {
  Connection db = open_file(path_);
  for (std::size_t k = 0; k < 2 * kMaxKeptStatements; ++k) {
    Statement s(db.get(), kKeepPrepared, "SELECT " + std::to_string(k));
    ASSERT_TRUE(s.step());
  }
  EXPECT_EQ(statements_of(db.get()), static_cast<int>(kMaxKeptStatements));
}

TEST_F(KeptStatements, GoWithTheirConnection) {
  Connection db = open_file(path_);
  exec(db.get(), "CREATE TABLE t (x INTEGER)");
  for (int k = 0; k < 3; ++k) {
    Statement s(db.get(), kKeepPrepared, "INSERT INTO t VALUES (?)");
    s.bind(1, k).run();
  }
  ASSERT_EQ(statements_of(db.get()), 1);
  ASSERT_EQ(descriptors_on(fs::canonical(path_)), 1);
  const fs::path file = fs::canonical(path_);
  db.reset();  // a statement left unfinalized would keep the file open (a zombie connection)
  EXPECT_EQ(descriptors_on(file), 0);

  // A new connection (perhaps at the same address) starts without kept statements.
  Connection other = open_file(path_);
  Statement s(other.get(), kKeepPrepared, "SELECT count(*) FROM t");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.int64(0), 3);
  EXPECT_EQ(statements_of(other.get()), 1);
}

}  // namespace
}  // namespace rheo::sql
