// The pickle interpreter on hand-built byte strings: the opcodes torch.save uses, and hostile
// input (truncation, unknown opcodes, stack underflow, cycles, deep nesting).
#include "model/checkpoint/pickle.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace kinema::model::pickle {
namespace {

std::string Bytes(std::initializer_list<int> ops, const std::string& tail = "") {
  std::string out;
  for (int op : ops) out.push_back(static_cast<char>(op));
  return out + tail;
}

void ExpectRejected(const std::string& bytes, const std::string& needle) {
  try {
    Pickle::Parse(bytes, "hand.pkl");
    ADD_FAILURE() << "accepted; expected an error mentioning '" << needle << "'";
  } catch (const PickleError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("hand.pkl"), std::string::npos) << e.what();
  }
}

TEST(PickleTest, ScalarsAndContainers) {
  // {'a': [1, -2, 300, 70000, 2**40, 1.5, None, True], 'b': (u'x', b'yz')}
  std::string p = Bytes({0x80, 2, '}', 'q', 0, '('});
  p += Bytes({'X', 1, 0, 0, 0}, "a");
  p += Bytes(
      {']', '(', 'K', 1, 'J', 0xfe, 0xff, 0xff, 0xff, 'M', 0x2c, 0x01, 'J', 0x70, 0x11, 1, 0});
  p += Bytes({0x8a, 6, 0, 0, 0, 0, 0, 1});
  p += Bytes({'G', 0x3f, 0xf8, 0, 0, 0, 0, 0, 0, 'N', 0x88, 'e'});
  p += Bytes({0x8c, 1}, "b");
  p += Bytes({0x8c, 1}, "x");
  p += Bytes({'C', 2}, "yz");
  p += Bytes({0x86, 'u', '.'});
  const Pickle pickle = Pickle::Parse(p, "hand.pkl");
  const Value& root = pickle.at(pickle.root());
  ASSERT_EQ(root.kind, Kind::kDict);
  EXPECT_EQ(pickle.Keys(root), (std::vector<std::string>{"a", "b"}));
  const Value* a = pickle.Find(root, "a");
  ASSERT_TRUE(a && a->kind == Kind::kList);
  ASSERT_EQ(a->items.size(), 8u);
  EXPECT_EQ(pickle.at(a->items[0]).integer, 1);
  EXPECT_EQ(pickle.at(a->items[1]).integer, -2);
  EXPECT_EQ(pickle.at(a->items[2]).integer, 300);
  EXPECT_EQ(pickle.at(a->items[3]).integer, 70000);
  EXPECT_EQ(pickle.at(a->items[4]).integer, int64_t{1} << 40);
  EXPECT_EQ(pickle.at(a->items[5]).number, 1.5);
  EXPECT_EQ(pickle.at(a->items[6]).kind, Kind::kNone);
  EXPECT_EQ(pickle.at(a->items[7]).kind, Kind::kBool);
  const Value* b = pickle.Find(root, "b");
  ASSERT_TRUE(b && b->kind == Kind::kTuple);
  EXPECT_EQ(pickle.at(b->items[0]).text, "x");
  EXPECT_EQ(pickle.at(b->items[1]).kind, Kind::kBytes);
}

TEST(PickleTest, NegativeLong1AndMemo) {
  // [-129 as LONG1, memo put/get of the same string twice]
  std::string p = Bytes({0x80, 2, ']', '(', 0x8a, 2, 0x7f, 0xff});
  p += Bytes({'X', 2, 0, 0, 0}, "hi");
  p += Bytes({'q', 7, 'h', 7, 'e', '.'});
  const Pickle pickle = Pickle::Parse(p, "hand.pkl");
  const Value& list = pickle.at(pickle.root());
  ASSERT_EQ(list.items.size(), 3u);
  EXPECT_EQ(pickle.at(list.items[0]).integer, -129);
  EXPECT_EQ(list.items[1], list.items[2]);  // the same object, as in Python
}

TEST(PickleTest, UnknownGlobalsBecomeOpaqueObjects) {
  // numpy.core.multiarray.scalar(...) with BUILD, as numpy scalars in a checkpoint appear.
  std::string p = Bytes({0x80, 2, 'c'}, "numpy.core.multiarray\nscalar\n");
  p += Bytes({'K', 3, 0x85, 'R', '}', 'b', '.'});
  const Pickle pickle = Pickle::Parse(p, "hand.pkl");
  const Value& object = pickle.at(pickle.root());
  EXPECT_EQ(object.kind, Kind::kObject);
  EXPECT_EQ(object.text, "numpy.core.multiarray.scalar");
}

TEST(PickleTest, TensorRebuildWithPersistentStorage) {
  std::string p = Bytes({0x80, 2, 'c'}, "torch._utils\n_rebuild_tensor_v2\n");
  p += Bytes({'(', '('});
  p += Bytes({'X', 7, 0, 0, 0}, "storage");
  p += Bytes({'c'}, "torch\nDoubleStorage\n");
  p += Bytes({'X', 1, 0, 0, 0}, "5");
  p += Bytes({'X', 3, 0, 0, 0}, "cpu");
  p += Bytes({'K', 6, 't', 'Q', 'K', 0, 'K', 2, 'K', 3, 0x86, 'K', 1, 'K', 2, 0x86, 0x89});
  p += Bytes({'c'}, "collections\nOrderedDict\n");
  p += Bytes({')', 'R', 't', 'R', '.'});
  const Pickle pickle = Pickle::Parse(p, "hand.pkl");
  const Value& tensor = pickle.at(pickle.root());
  ASSERT_EQ(tensor.kind, Kind::kTensor);
  EXPECT_EQ(tensor.tensor.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(tensor.tensor.strides, (std::vector<int64_t>{1, 2}));
  const Value& storage = pickle.at(tensor.tensor.storage);
  EXPECT_EQ(storage.storage_type, "DoubleStorage");
  EXPECT_EQ(storage.text, "5");
  EXPECT_EQ(storage.integer, 6);
}

TEST(PickleTest, HostileInputIsRejected) {
  ExpectRejected("", "without a STOP");
  ExpectRejected(Bytes({0x80, 2, ']'}), "without a STOP");
  ExpectRejected(Bytes({0x80, 2, 'X', 0xff, 0xff, 0xff, 0x7f, 'a'}), "more bytes");
  ExpectRejected(Bytes({0x80, 2, 0x8d, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff}),
                 "more bytes");
  ExpectRejected(Bytes({0x80, 2, 'a', '.'}), "empty stack");
  ExpectRejected(Bytes({0x80, 2, '.'}), "empty stack");
  ExpectRejected(Bytes({0x80, 2, 'h', 3, '.'}), "memo entry 3");
  ExpectRejected(Bytes({0x80, 2, 'K', 1, 'K', 2, 'a', '.'}), "APPEND to a non-list");
  ExpectRejected(Bytes({0x80, 2, 't', '.'}), "MARK");
  ExpectRejected(Bytes({0x80, 2, 0x82, 1, '.'}), "unsupported");
  ExpectRejected(Bytes({0x80, 2, 0xff}), "unknown opcode");
  ExpectRejected(Bytes({0x80, 9}), "protocol");
  // A tensor whose storage argument is not a storage.
  ExpectRejected(Bytes({0x80, 2, 'c'}, "torch._utils\n_rebuild_tensor_v2\n") +
                     Bytes({'(', 'K', 1, 'K', 0, ')', ')', 't', 'R', '.'}),
                 "not a storage");
  // MARK items stay below the mark: popping past it is an error.
  ExpectRejected(Bytes({0x80, 2, 'K', 1, '(', '0', '.'}), "empty stack");
}

TEST(PickleTest, CyclesAndDeepNestingAreHarmless) {
  // l = []; l.append(l)  -- a cycle: no leak, no infinite loop.
  const Pickle cycle = Pickle::Parse(Bytes({0x80, 2, ']', 'q', 0, 'h', 0, 'a', '.'}), "hand.pkl");
  EXPECT_EQ(cycle.at(cycle.root()).items.front(), cycle.root());
  // 200 000 nested lists: no recursion anywhere (parse, lookup, destruction).
  std::string deep = Bytes({0x80, 2});
  for (int i = 0; i < 200000; ++i) deep += Bytes({']'});
  for (int i = 0; i < 199999; ++i) deep += Bytes({'a'});
  deep += '.';
  const Pickle nested = Pickle::Parse(deep, "hand.pkl");
  EXPECT_EQ(nested.at(nested.root()).items.size(), 1u);
}

// The data.pkl of a real checkpoint, cut out of its (stored, uncompressed) zip entry, which
// torch ends with a data descriptor ("PK\7\8").
std::string RealPickle() {
  const char* env = std::getenv("PARITY_FIXTURES");
  const std::string dir = env && *env ? env : std::string(KINEMA_SHARED_DIR) + "/fixtures/parity_a";
  std::ifstream in(dir + "/trans.pth", std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  const std::string zip = s.str();
  const auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(zip[at + i]);
    return v;
  };
  for (size_t pos = zip.find("PK\x03\x04"); pos != std::string::npos;
       pos = zip.find("PK\x03\x04", pos + 4)) {
    const size_t name_length = u32(pos + 26) & 0xffff, extra_length = u32(pos + 28) & 0xffff;
    const std::string name = zip.substr(pos + 30, name_length);
    if (name.size() > 9 && name.compare(name.size() - 9, 9, "/data.pkl") == 0) {
      const size_t begin = pos + 30 + name_length + extra_length;
      return zip.substr(begin, zip.find("PK\x07\x08", begin) - begin);
    }
  }
  return "";
}

TEST(PickleTest, MutatedRealPicklesNeverCrash) {
  const std::string original = RealPickle();
  ASSERT_GT(original.size(), 1000u);
  const Pickle pickle = Pickle::Parse(original, "trans/data.pkl");
  EXPECT_EQ(pickle.Keys(pickle.at(pickle.root())),
            (std::vector<std::string>{"trans", "scheduler", "optimizer"}));
  std::mt19937 random(5);
  int rejected = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    std::string bad = original;
    if (trial % 4 == 0) {
      bad.resize(random() % bad.size());
    } else {
      for (int k = 0; k < 1 + trial % 3; ++k)
        bad[random() % bad.size()] = static_cast<char>(random());
    }
    try {
      Pickle::Parse(bad, "mutated.pkl");
    } catch (const PickleError&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 0);
}

}  // namespace
}  // namespace kinema::model::pickle
