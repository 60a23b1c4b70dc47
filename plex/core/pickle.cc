#include "plex/core/pickle.h"

#include <cstdio>
#include <cstring>
#include <unordered_map>

#include "plex/core/error.h"

namespace plex::pickle {

const char* KindName(Kind kind) {
  switch (kind) {
    case Kind::kNone:
      return "None";
    case Kind::kBool:
      return "bool";
    case Kind::kInt:
      return "int";
    case Kind::kFloat:
      return "float";
    case Kind::kString:
      return "str";
    case Kind::kBytes:
      return "bytes";
    case Kind::kTuple:
      return "tuple";
    case Kind::kList:
      return "list";
    case Kind::kDict:
      return "dict";
    case Kind::kGlobal:
      return "global";
    case Kind::kCall:
      return "call";
    case Kind::kPersistentId:
      return "persistent id";
  }
  return "?";
}

namespace {

constexpr int kMark = -2;  // stack entry for MARK

Object Of(Kind kind) {
  Object o;
  o.kind = kind;
  return o;
}

class Parser {
 public:
  Parser(std::string_view data, size_t offset, const std::string& what) : d_(data), pos_(offset), what_(what) {}

  Pickle Run() {
    if (pos_ >= d_.size()) Fail("no pickle data (the file ends before it)");
    while (true) {
      op_pos_ = pos_;
      const uint8_t op = U8();
      switch (op) {
        case 0x80: {  // PROTO
          const uint8_t proto = U8();
          if (proto > 5) Fail("pickle protocol " + std::to_string(proto) + " (at most 5 is known)");
          break;
        }
        case 0x95:
          Take(8);
          break;     // FRAME: a length hint only
        case '.': {  // STOP
          Pickle p;
          p.root = Pop();
          p.objects = std::move(objects_);
          p.end = pos_;
          return p;
        }
        case '(':
          stack_.push_back(kMark);
          break;
        case '0':
          Pop();
          break;  // POP
        case '1':
          PopMark();
          break;  // POP_MARK
        case '2':
          Push(Top());
          break;  // DUP
        case 'N':
          Push(New(Kind::kNone));
          break;
        case 0x88:
          PushBool(true);
          break;  // NEWTRUE
        case 0x89:
          PushBool(false);
          break;  // NEWFALSE
        case 'J':
          PushInt(static_cast<int32_t>(LE(4)));
          break;  // BININT
        case 'K':
          PushInt(U8());
          break;  // BININT1
        case 'M':
          PushInt(static_cast<int64_t>(LE(2)));
          break;  // BININT2
        case 0x8a:
          PushLong(U8());
          break;  // LONG1
        case 0x8b:
          PushLong(Length(LE(4)));
          break;  // LONG4
        case 'I':
          PushTextInt();
          break;  // INT (protocol 0)
        case 'L':
          PushTextInt();
          break;     // LONG (protocol 0)
        case 'G': {  // BINFLOAT, big-endian
          uint64_t bits = 0;
          for (int k = 0; k < 8; ++k) bits = (bits << 8) | U8();
          Object o = Of(Kind::kFloat);
          std::memcpy(&o.f, &bits, sizeof(bits));
          Push(Add(std::move(o)));
          break;
        }
        case 'X':
          PushText(Kind::kString, Length(LE(4)));
          break;  // BINUNICODE
        case 0x8c:
          PushText(Kind::kString, U8());
          break;  // SHORT_BINUNICODE
        case 0x8d:
          PushText(Kind::kString, Length(LE(8)));
          break;  // BINUNICODE8
        case 'T':
          PushText(Kind::kString, Length(LE(4)));
          break;  // BINSTRING
        case 'U':
          PushText(Kind::kString, U8());
          break;  // SHORT_BINSTRING
        case 'B':
          PushText(Kind::kBytes, Length(LE(4)));
          break;  // BINBYTES
        case 'C':
          PushText(Kind::kBytes, U8());
          break;  // SHORT_BINBYTES
        case 0x8e:
          PushText(Kind::kBytes, Length(LE(8)));
          break;  // BINBYTES8
        case ')':
          Push(New(Kind::kTuple));
          break;  // EMPTY_TUPLE
        case 't':
          PushSequence(Kind::kTuple, PopMark());
          break;  // TUPLE
        case 0x85:
          PushTuple(1);
          break;  // TUPLE1
        case 0x86:
          PushTuple(2);
          break;  // TUPLE2
        case 0x87:
          PushTuple(3);
          break;  // TUPLE3
        case ']':
          Push(New(Kind::kList));
          break;  // EMPTY_LIST
        case 'l':
          PushSequence(Kind::kList, PopMark());
          break;     // LIST
        case 'a': {  // APPEND
          const int v = Pop();
          Append(Top(), {v});
          break;
        }
        case 'e': {  // APPENDS
          std::vector<int> items = PopMark();
          Append(Top(), items);
          break;
        }
        case '}':
          Push(New(Kind::kDict));
          break;     // EMPTY_DICT
        case 'd': {  // DICT
          std::vector<int> items = PopMark();
          if (items.size() % 2) Fail("DICT with an odd number of items");
          const int dict = New(Kind::kDict);
          objects_[dict].items = std::move(items);
          Push(dict);
          break;
        }
        case 's': {  // SETITEM
          const int v = Pop(), k = Pop();
          SetItems(Top(), {k, v});
          break;
        }
        case 'u': {  // SETITEMS
          std::vector<int> items = PopMark();
          if (items.size() % 2) Fail("SETITEMS with an odd number of items");
          SetItems(Top(), items);
          break;
        }
        case 'c': {  // GLOBAL "module\nname\n"
          std::string module = Line(), name = Line();
          Push(Global(module + "." + name));
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          const int name = Pop(), module = Pop();
          if (KindOf(module) != Kind::kString || KindOf(name) != Kind::kString) Fail("STACK_GLOBAL needs two strings");
          Push(Global(objects_[module].s + "." + objects_[name].s));
          break;
        }
        case 'R':     // REDUCE
        case 0x81: {  // NEWOBJ (cls, args): the same record
          const int args = Pop(), callable = Pop();
          if (KindOf(args) != Kind::kTuple)
            Fail("REDUCE/NEWOBJ arguments are a " + std::string(KindName(KindOf(args))) + ", not a tuple");
          if (KindOf(callable) == Kind::kGlobal && objects_[callable].s == "collections.OrderedDict") {
            if (!objects_[args].items.empty()) Fail("OrderedDict called with arguments");
            Push(New(Kind::kDict));
            break;
          }
          const int call = New(Kind::kCall);
          objects_[call].items = {callable, args};
          Push(call);
          break;
        }
        case 'b': {  // BUILD
          const int state = Pop();
          const int obj = Top();
          if (KindOf(obj) != Kind::kDict && KindOf(obj) != Kind::kCall)
            Fail("BUILD on a " + std::string(KindName(KindOf(obj))));
          objects_[obj].state = state;  // state_dict's _metadata: kept, never applied
          break;
        }
        case 'Q': {  // BINPERSID
          const int id = Pop();
          const int p = New(Kind::kPersistentId);
          objects_[p].items = {id};
          Push(p);
          break;
        }
        case 'q':
          memo_[U8()] = Top();
          break;  // BINPUT
        case 'r':
          memo_[static_cast<uint32_t>(LE(4))] = Top();
          break;  // LONG_BINPUT
        case 0x94:
          memo_[static_cast<uint32_t>(memo_.size())] = Top();
          break;  // MEMOIZE
        case 'h':
          Push(Memo(U8()));
          break;  // BINGET
        case 'j':
          Push(Memo(static_cast<uint32_t>(LE(4))));
          break;  // LONG_BINGET
        default: {
          char hex[8];
          std::snprintf(hex, sizeof(hex), "0x%02x", op);
          Fail(std::string("unsupported pickle opcode ") + hex);
        }
      }
    }
  }

 private:
  [[noreturn]] void Fail(const std::string& why) const {
    throw UserError(what_ + ": " + why + " (byte " + std::to_string(op_pos_) + ")");
  }
  void Need(size_t n) const {
    if (n > d_.size() - pos_) Fail("truncated: the data ends inside an opcode");
  }
  std::string_view Take(size_t n) {
    Need(n);
    std::string_view v = d_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  uint8_t U8() { return static_cast<uint8_t>(Take(1)[0]); }
  uint64_t LE(int bytes) {
    std::string_view b = Take(static_cast<size_t>(bytes));
    uint64_t v = 0;
    for (int k = bytes - 1; k >= 0; --k) v = (v << 8) | static_cast<uint8_t>(b[static_cast<size_t>(k)]);
    return v;
  }
  // a claimed length is checked against what is left before anything is allocated
  size_t Length(uint64_t n) {
    if (n > d_.size() - pos_)
      Fail("claims " + std::to_string(n) + " bytes, only " + std::to_string(d_.size() - pos_) + " left");
    return static_cast<size_t>(n);
  }
  std::string Line() {
    const size_t nl = d_.find('\n', pos_);
    if (nl == std::string_view::npos) Fail("truncated: a text argument has no end of line");
    std::string s(d_.substr(pos_, nl - pos_));
    pos_ = nl + 1;
    return s;
  }

  plex::pickle::Kind KindOf(int index) const { return objects_[static_cast<size_t>(index)].kind; }
  int Add(Object o) {
    objects_.push_back(std::move(o));
    return static_cast<int>(objects_.size() - 1);
  }
  int New(plex::pickle::Kind k) { return Add(Of(k)); }
  int Global(std::string name) {
    Object o = Of(Kind::kGlobal);
    o.s = std::move(name);
    return Add(std::move(o));
  }
  void Push(int index) { stack_.push_back(index); }
  void PushBool(bool b) {
    Object o = Of(Kind::kBool);
    o.i = b;
    Push(Add(std::move(o)));
  }
  void PushInt(int64_t v) {
    Object o = Of(Kind::kInt);
    o.i = v;
    Push(Add(std::move(o)));
  }
  // little-endian two's complement of n bytes; torch.save's magic number needs 10 bytes, so
  // longer values are kept exactly as their bytes (kBytes) rather than refused
  void PushLong(size_t n) {
    std::string_view b = Take(n);
    if (n <= 8) {
      uint64_t v = 0;
      for (size_t k = n; k-- > 0;) v = (v << 8) | static_cast<uint8_t>(b[k]);
      if (n > 0 && n < 8 && (static_cast<uint8_t>(b[n - 1]) & 0x80)) v |= ~uint64_t{0} << (8 * n);  // sign-extend
      PushInt(static_cast<int64_t>(v));
      return;
    }
    Object o = Of(Kind::kBytes);
    o.s = std::string(b);
    o.i = 1;  // marks a long kept as bytes
    Push(Add(std::move(o)));
  }
  void PushTextInt() {
    std::string line = Line();
    if (!line.empty() && line.back() == 'L') line.pop_back();
    if (line == "00" || line == "01") return PushBool(line == "01");
    try {
      size_t used = 0;
      const long long v = std::stoll(line, &used);
      if (used != line.size()) throw std::invalid_argument(line);
      PushInt(v);
    } catch (const std::exception&) {
      Fail("INT argument '" + line.substr(0, 40) + "' is not a 64-bit integer");
    }
  }
  void PushText(plex::pickle::Kind k, size_t n) {
    Object o = Of(k);
    o.s = std::string(Take(n));
    Push(Add(std::move(o)));
  }
  void PushSequence(plex::pickle::Kind k, std::vector<int> items) {
    const int seq = New(k);
    objects_[static_cast<size_t>(seq)].items = std::move(items);
    Push(seq);
  }
  void PushTuple(size_t n) {
    std::vector<int> items(n);
    for (size_t k = n; k-- > 0;) items[k] = Pop();
    PushSequence(Kind::kTuple, std::move(items));
  }
  void Append(int list, const std::vector<int>& items) {
    if (KindOf(list) != Kind::kList) Fail("APPEND to a " + std::string(KindName(KindOf(list))));
    auto& v = objects_[static_cast<size_t>(list)].items;
    v.insert(v.end(), items.begin(), items.end());
  }
  void SetItems(int dict, const std::vector<int>& items) {
    if (KindOf(dict) != Kind::kDict) Fail("SETITEM on a " + std::string(KindName(KindOf(dict))));
    auto& v = objects_[static_cast<size_t>(dict)].items;
    v.insert(v.end(), items.begin(), items.end());
  }

  int Pop() {
    if (stack_.empty() || stack_.back() == kMark) Fail("stack underflow");
    const int v = stack_.back();
    stack_.pop_back();
    return v;
  }
  int Top() const {
    if (stack_.empty() || stack_.back() == kMark) Fail("stack underflow");
    return stack_.back();
  }
  std::vector<int> PopMark() {
    size_t k = stack_.size();
    while (k > 0 && stack_[k - 1] != kMark) --k;
    if (k == 0) Fail("no MARK on the stack");
    std::vector<int> items(stack_.begin() + static_cast<std::ptrdiff_t>(k), stack_.end());
    stack_.resize(k - 1);
    return items;
  }
  int Memo(uint32_t key) const {
    auto it = memo_.find(key);
    if (it == memo_.end()) Fail("memo entry " + std::to_string(key) + " was never stored");
    return it->second;
  }

  std::string_view d_;
  size_t pos_;
  size_t op_pos_ = 0;
  const std::string& what_;
  std::vector<Object> objects_;
  std::vector<int> stack_;
  std::unordered_map<uint32_t, int> memo_;
};

}  // namespace

Pickle Parse(std::string_view data, size_t offset, const std::string& what) {
  if (offset > data.size()) throw UserError(what + ": offset " + std::to_string(offset) + " is past the end");
  return Parser(data, offset, what).Run();
}

}  // namespace plex::pickle
