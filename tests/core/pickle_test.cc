// The restricted pickle reader on hand-made pickles: what it builds, and the errors it gives
// for hostile input (claimed lengths past the end, underflow, unknown memo, unknown opcodes).
#include <gtest/gtest.h>

#include "plex/core/error.h"
#include "plex/core/pickle.h"

namespace plex::pickle {
namespace {

std::string P(std::initializer_list<int> bytes) {
  std::string s;
  for (int b : bytes) s.push_back(static_cast<char>(b));
  return s;
}

std::string ErrorOf(const std::string& data) {
  try {
    Parse(data, 0, "x.pkl");
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

TEST(Pickle, OrderedDictBecomesADictAndBuildIsRecordedNotRun) {
  // PROTO 2; GLOBAL collections OrderedDict; EMPTY_TUPLE; REDUCE; MARK 'k' BININT1 5 SETITEMS;
  // EMPTY_DICT BUILD; STOP
  std::string d = P({0x80, 2}) + "ccollections\nOrderedDict\n" +
                  P({')', 'R', '(', 'X', 1, 0, 0, 0, 'k', 'K', 5, 'u', '}', 'b', '.'});
  Pickle p = Parse(d);
  const Object& root = p.at(p.root);
  ASSERT_EQ(root.kind, Kind::kDict);
  ASSERT_EQ(root.items.size(), 2u);
  EXPECT_EQ(p.at(root.items[0]).s, "k");
  EXPECT_EQ(p.at(root.items[1]).i, 5);
  EXPECT_EQ(p.at(root.state).kind, Kind::kDict);
  EXPECT_EQ(p.end, d.size());
}

TEST(Pickle, CallsAndPersistentIdsAreRecords) {
  // GLOBAL os system; MARK BINUNICODE 'ls' TUPLE; REDUCE -> a call record, nothing executed
  std::string d = "cos\nsystem\n" + P({'(', 'X', 2, 0, 0, 0, 'l', 's', 't', 'R', '.'});
  Pickle p = Parse(d);
  const Object& call = p.at(p.root);
  ASSERT_EQ(call.kind, Kind::kCall);
  EXPECT_EQ(p.at(call.items[0]).s, "os.system");
  // BININT1 3; BINPERSID
  Pickle q = Parse(P({'K', 3, 'Q', '.'}));
  ASSERT_EQ(q.at(q.root).kind, Kind::kPersistentId);
  EXPECT_EQ(q.at(q.at(q.root).items[0]).i, 3);
}

TEST(Pickle, IntegersFloatsAndMemo) {
  // BININT -2; LONG1 2 bytes 0xff7f; BINFLOAT 1.5; MARK ... TUPLE; BINPUT 0; BINGET 0; TUPLE2
  std::string d = P({'(', 'J', 0xfe, 0xff, 0xff, 0xff, 0x8a, 2,   0xff, 0x7f, 'G', 0x3f, 0xf8,
                     0,   0,   0,    0,    0,    0,    't',  'q', 0,    'h',  0,   0x86, '.'});
  Pickle p = Parse(d);
  const Object& pair = p.at(p.root);
  ASSERT_EQ(pair.items.size(), 2u);
  EXPECT_EQ(pair.items[0], pair.items[1]);  // memo returns the same object
  const Object& t = p.at(pair.items[0]);
  EXPECT_EQ(p.at(t.items[0]).i, -2);
  EXPECT_EQ(p.at(t.items[1]).i, 0x7fff);
  EXPECT_DOUBLE_EQ(p.at(t.items[2]).f, 1.5);
  // a 10-byte long (torch.save's magic number) is kept as its bytes
  Pickle m = Parse(P({0x8a, 10, 0x6c, 0xfc, 0x9c, 0x46, 0xf9, 0x20, 0x6a, 0xa8, 0x50, 0x19, '.'}));
  EXPECT_EQ(m.at(m.root).kind, Kind::kBytes);
  EXPECT_EQ(m.at(m.root).s.size(), 10u);
}

TEST(Pickle, HostileInputIsANamedError) {
  // a string claiming 4 GB in a 10-byte input: refused before any allocation
  EXPECT_NE(ErrorOf(P({'X', 0xff, 0xff, 0xff, 0xff, 'a', '.'})).find("claims 4294967295 bytes"), std::string::npos);
  EXPECT_NE(ErrorOf(P({'t', '.'})).find("no MARK"), std::string::npos);
  EXPECT_NE(ErrorOf(P({'.'})).find("stack underflow"), std::string::npos);
  EXPECT_NE(ErrorOf(P({'h', 9, '.'})).find("memo entry 9 was never stored"), std::string::npos);
  EXPECT_NE(ErrorOf(P({0x80, 9})).find("protocol 9"), std::string::npos);
  EXPECT_NE(ErrorOf(P({0xff})).find("unsupported pickle opcode 0xff (byte 0)"), std::string::npos);
  EXPECT_NE(ErrorOf(P({'K'})).find("truncated"), std::string::npos);
  EXPECT_NE(ErrorOf(P({'K', 0, 'K', 1, 'K', 2, 's', '.'})).find("SETITEM on a int"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("no pickle data"), std::string::npos);
  EXPECT_NE(ErrorOf("cos\nsys").find("no end of line"), std::string::npos);
}

}  // namespace
}  // namespace plex::pickle
