#include "twin/rsi/message.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace twin::rsi {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
         c == '-' || c == ':';
}
bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const char x = a[i] >= 'a' && a[i] <= 'z' ? a[i] - 32 : a[i];
    const char y = b[i] >= 'a' && b[i] <= 'z' ? b[i] - 32 : b[i];
    if (x != y) return false;
  }
  return true;
}

// Numbers come as text inside the datagram: copy to a terminated buffer first.
bool to_double(std::string_view text, double* out) {
  char buf[64];
  if (text.empty() || text.size() >= sizeof buf) return false;
  std::memcpy(buf, text.data(), text.size());
  buf[text.size()] = '\0';
  char* end = nullptr;
  const double v = std::strtod(buf, &end);
  while (end && is_space(*end)) ++end;
  if (end == buf || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}
bool to_u64(std::string_view text, std::uint64_t* out) {
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  if (text.empty() || text.size() > 20) return false;
  std::uint64_t v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    // Checked before multiplying: a wrapped product can land above v (9e19 would read as 1.6e19).
    const auto digit = static_cast<std::uint64_t>(c - '0');
    if (v > (UINT64_MAX - digit) / 10) return false;
    v = v * 10 + digit;
  }
  *out = v;
  return true;
}

// A tiny pull scanner over the protocol's XML subset: elements with attributes,
// text content, <?..?> and <!--..--> skipped. Every step is bounds-checked.
class Scanner {
 public:
  explicit Scanner(std::string_view s) : s_(s) {}

  struct Attribute {
    std::string_view name, value;
  };
  struct Tag {
    std::string_view name;
    bool closing = false, self_closing = false;
    std::array<Attribute, kMaxAttributes> attributes;
    int n_attributes = 0;
    std::string_view text;  // the text right after an opening tag, up to the next '<'
  };

  // Next tag; false at the end (ok() tells whether that end was clean).
  bool next(Tag* t) {
    for (;;) {
      while (i_ < s_.size() && s_[i_] != '<') {
        if (!is_space(s_[i_]) && depth_ == 0) return bad();
        ++i_;
      }
      if (i_ >= s_.size()) return false;
      if (s_.substr(i_, 4) == "<!--") {
        const size_t end = s_.find("-->", i_ + 4);
        if (end == std::string_view::npos) return bad();
        i_ = end + 3;
        continue;
      }
      if (s_.substr(i_, 2) == "<?") {
        const size_t end = s_.find("?>", i_ + 2);
        if (end == std::string_view::npos) return bad();
        i_ = end + 2;
        continue;
      }
      break;
    }
    ++i_;  // '<'
    *t = Tag{};
    if (i_ < s_.size() && s_[i_] == '/') {
      t->closing = true;
      ++i_;
    }
    const size_t name_start = i_;
    while (i_ < s_.size() && is_name_char(s_[i_])) ++i_;
    if (i_ == name_start) return bad();
    t->name = s_.substr(name_start, i_ - name_start);
    for (;;) {
      while (i_ < s_.size() && is_space(s_[i_])) ++i_;
      if (i_ >= s_.size()) return bad();
      if (s_[i_] == '>') {
        ++i_;
        break;
      }
      if (s_[i_] == '/' && !t->closing) {
        if (i_ + 1 >= s_.size() || s_[i_ + 1] != '>') return bad();
        i_ += 2;
        t->self_closing = true;
        break;
      }
      if (t->closing) return bad();
      const size_t a = i_;
      while (i_ < s_.size() && is_name_char(s_[i_])) ++i_;
      if (i_ == a) return bad();
      const std::string_view name = s_.substr(a, i_ - a);
      while (i_ < s_.size() && is_space(s_[i_])) ++i_;
      if (i_ >= s_.size() || s_[i_] != '=') return bad();
      ++i_;
      while (i_ < s_.size() && is_space(s_[i_])) ++i_;
      if (i_ >= s_.size() || (s_[i_] != '"' && s_[i_] != '\'')) return bad();
      const char quote = s_[i_++];
      const size_t v = i_;
      while (i_ < s_.size() && s_[i_] != quote) ++i_;
      if (i_ >= s_.size()) return bad();
      if (t->n_attributes == static_cast<int>(t->attributes.size())) {
        too_many_ = true;
        return bad();
      }
      t->attributes[t->n_attributes++] = {name, s_.substr(v, i_ - v)};
      ++i_;
    }
    if (t->closing) {
      if (--depth_ < 0) return bad();
    } else if (!t->self_closing) {
      ++depth_;
      const size_t text_start = i_;
      while (i_ < s_.size() && s_[i_] != '<') ++i_;
      t->text = s_.substr(text_start, i_ - text_start);
    }
    return true;
  }

  bool ok() const { return ok_ && depth_ == 0; }
  bool too_many() const { return too_many_; }

 private:
  bool bad() {
    ok_ = false;
    return false;
  }
  std::string_view s_;
  size_t i_ = 0;
  int depth_ = 0;
  bool ok_ = true, too_many_ = false;
};


std::string_view attribute(const Scanner::Tag& t, std::string_view name, bool ignore_case = false) {
  for (int k = 0; k < t.n_attributes; ++k)
    if (ignore_case ? iequals(t.attributes[k].name, name) : t.attributes[k].name == name) return t.attributes[k].value;
  return {};
}

bool blank(std::string_view s) {
  for (char c : s)
    if (!is_space(c)) return false;
  return true;
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// A value as its type reads it. BOOL: 0/1/TRUE/FALSE in any case, or nothing
// (an empty <Stop/> is no stop); STRING: anything, read as 0.
bool read_value(std::string_view text, ValueType type, double* out) {
  text = trimmed(text);
  switch (type) {
    case ValueType::kString: *out = 0; return true;
    case ValueType::kBool:
      if (text.empty() || iequals(text, "FALSE")) return *out = 0, true;
      if (iequals(text, "TRUE")) return *out = 1, true;
      return to_double(text, out);
    case ValueType::kDouble: return to_double(text, out);
    case ValueType::kLong:
      // Only what the writer can write back as an integer.
      return to_double(text, out) && std::abs(*out) <= kMaxLong;
  }
  return false;
}

// snprintf into a moving window; false once it does not fit.
class Writer {
 public:
  Writer(char* buffer, size_t capacity) : b_(buffer), cap_(capacity) {}
  template <typename... Args>
  bool put(const char* format, Args... args) {
    if (!ok_) return false;
    const int n = std::snprintf(b_ + len_, cap_ - len_, format, args...);
    if (n < 0 || static_cast<size_t>(n) >= cap_ - len_) return ok_ = false;
    len_ += static_cast<size_t>(n);
    return true;
  }
  // Six decimals as RSI writes them. From 1e15 on, 17 significant digits in
  // exponent form: at most 24 characters, within the parser's 63 for every finite
  // double, and exact (rounding to fewer digits could print DBL_MAX as a number
  // past it, which reads back as inf and is refused).
  void number(double v, ValueType type) {
    if (type == ValueType::kString) return;
    if (!std::isfinite(v)) v = 0;
    if (type == ValueType::kBool) put("%d", v != 0 ? 1 : 0);
    else if (type == ValueType::kLong) put("%lld", static_cast<long long>(std::clamp(std::round(v), -kMaxLong, kMaxLong)));
    else if (std::abs(v) < 1e15) put("%.6f", v);
    else put("%.16e", v);
  }
  size_t done() const { return ok_ ? len_ : 0; }

 private:
  char* b_;
  size_t cap_, len_ = 0;
  bool ok_ = true;
};

const char* const kCartesian[kValues] = {"X", "Y", "Z", "A", "B", "C"};
const char* const kAxisNames[kValues] = {"A1", "A2", "A3", "A4", "A5", "A6"};
const char* const kExternalNames[kValues] = {"E1", "E2", "E3", "E4", "E5", "E6"};

int index_in(const char* const* names, const std::string& member) {
  for (int k = 0; k < kValues; ++k)
    if (member == names[k]) return k;
  return -1;
}

// What the twin makes of a value: the controller's own (DEF_) on SEND; on
// RECEIVE, by its member name (the twin's RSI diagram).
Binding bind(Side side, const WireValue& v, int* member) {
  *member = 0;
  if (side == Side::kSend) {
    if (v.tag.rfind("DEF_", 0) != 0) {
      // Channels the twin's diagram wires from its GEARTORQUE and MOTORCURRENT objects.
      const int axis = index_in(kAxisNames, v.member), external = index_in(kExternalNames, v.member);
      if ((v.element != "GearTorque" && v.element != "MotorCurrent") || (axis < 0 && external < 0)) return Binding::kNone;
      *member = axis >= 0 ? axis : external;
      if (v.element == "GearTorque") return axis >= 0 ? Binding::kGearTorque : Binding::kGearTorqueExt;
      return axis >= 0 ? Binding::kMACur : Binding::kMECur;
    }
    static const std::pair<const char*, Binding> internal[] = {
        {"RIst", Binding::kRIst},   {"RSol", Binding::kRSol},   {"AIPos", Binding::kAIPos},
        {"ASPos", Binding::kASPos}, {"EIPos", Binding::kEIPos}, {"ESPos", Binding::kESPos},
        {"MACur", Binding::kMACur}, {"MECur", Binding::kMECur}, {"Delay", Binding::kDelay}};
    for (const auto& [element, binding] : internal)
      if (v.element == element) {
        if (binding == Binding::kDelay) return binding;
        const char* const* names = binding == Binding::kRIst || binding == Binding::kRSol ? kCartesian
                                   : binding == Binding::kEIPos || binding == Binding::kESPos || binding == Binding::kMECur
                                       ? kExternalNames
                                       : kAxisNames;
        *member = std::max(0, index_in(names, v.member));
        return binding;
      }
    return Binding::kNone;
  }
  if (v.tag.rfind("DEF_", 0) == 0 || v.type == ValueType::kString) return Binding::kNone;
  if (v.member.empty()) return v.element == "Stop" ? Binding::kStop : Binding::kNone;
  if ((*member = index_in(kAxisNames, v.member)) >= 0) return Binding::kAxisCorrection;
  if ((*member = index_in(kExternalNames, v.member)) >= 0) return Binding::kExternalCorrection;
  if ((*member = index_in(kCartesian, v.member)) >= 0) return Binding::kCartesianCorrection;
  *member = 0;
  return Binding::kNone;
}

template <typename Robot>  // RobotMessage, const or not
auto robot_values(Robot* m, Binding b) -> decltype(&m->rist) {
  switch (b) {
    case Binding::kRIst: return &m->rist;
    case Binding::kRSol: return &m->rsol;
    case Binding::kAIPos: return &m->aipos;
    case Binding::kASPos: return &m->aspos;
    case Binding::kEIPos: return &m->eipos;
    case Binding::kESPos: return &m->espos;
    case Binding::kMACur: return &m->macur;
    case Binding::kMECur: return &m->mecur;
    case Binding::kGearTorque: return &m->torque;
    case Binding::kGearTorqueExt: return &m->torque_ext;
    default: return nullptr;
  }
}
template <typename Sensor>
auto sensor_values(Sensor* m, Binding b) -> decltype(&m->ak) {
  switch (b) {
    case Binding::kAxisCorrection: return &m->ak;
    case Binding::kExternalCorrection: return &m->ek;
    case Binding::kCartesianCorrection: return &m->rk;
    default: return nullptr;
  }
}

// Configs of every internal value and of the usual corrections, for the lenient readers.
RsiConfig lenient_config() {
  RsiConfig c;
  c.file = "the built-in reader";
  for (const char* tag : {"DEF_RIst", "DEF_RSol", "DEF_AIPos", "DEF_ASPos", "DEF_EIPos", "DEF_ESPos", "DEF_MACur",
                          "DEF_MECur", "DEF_Delay"})
    c.send.push_back({tag, ValueType::kDouble, kInternal, false, 0});
  for (int k = 0; k <= kValues; ++k)  // GearTorque.A1..A6, E1
    c.send.push_back({std::string("GearTorque.") + (k < kValues ? kAxisNames[k] : "E1"), ValueType::kDouble, k + 1, false, 0});
  for (const char* element : {"AK", "EK"})
    for (int k = 0; k < kValues; ++k)
      c.receive.push_back({std::string(element) + "." + (element[0] == 'A' ? kAxisNames : kExternalNames)[k],
                           ValueType::kDouble, 0, false, 0});
  for (int k = 0; k < kValues; ++k) c.receive.push_back({std::string("RKorr.") + kCartesian[k], ValueType::kDouble, 0, false, 0});
  c.receive.push_back({"Stop", ValueType::kBool, 0, false, 0});
  return c;
}
const Layout& lenient_layout() {
  static const Layout layout(lenient_config());
  return layout;
}

}  // namespace

const char* to_string(ParseStatus status) {
  switch (status) {
    case ParseStatus::kOk: return "ok";
    case ParseStatus::kEmpty: return "empty datagram";
    case ParseStatus::kTooLong: return "datagram too long";
    case ParseStatus::kMalformed: return "malformed message";
    case ParseStatus::kWrongRoot: return "not the expected message (root or SENTYPE)";
    case ParseStatus::kNoIpoc: return "no IPOC";
    case ParseStatus::kTooManyValues: return "more values than the config declares";
  }
  return "?";
}

ParseStatus parse_robot_message(std::string_view datagram, RobotMessage* out) {
  return lenient_layout().parse_robot(datagram, out);
}

ParseStatus parse_sensor_message(std::string_view datagram, std::string_view sentype, SensorMessage* out) {
  return lenient_layout().parse_sensor_as(datagram, sentype, out);
}

Layout::Layout(const RsiConfig& config) {
  if (config.sentype.size() >= sentype_.size()) throw std::runtime_error(config.file + ": SENTYPE too long");
  std::memcpy(sentype_.data(), config.sentype.c_str(), config.sentype.size() + 1);
  for (const Side side : {Side::kSend, Side::kReceive}) {
    // One XML element per name, its values together, in the order of first mention.
    const std::vector<WireValue> values = wire_values(config, side);
    std::vector<bool> placed(values.size());
    for (size_t a = 0; a < values.size(); ++a) {
      if (placed[a]) continue;
      for (size_t b = a; b < values.size(); ++b)
        if (!placed[b] && values[b].element == values[a].element) {
          add(side, values[b], config.file);
          placed[b] = true;
        }
    }
  }
}

void Layout::add(Side side, const WireValue& w, const std::string& file) {
  auto& values = side == Side::kSend ? send_ : receive_;
  auto& elements = side == Side::kSend ? send_elements_ : receive_elements_;
  int& n = side == Side::kSend ? n_send_ : n_receive_;
  int& n_elements = side == Side::kSend ? n_send_elements_ : n_receive_elements_;
  if (n == kMaxWireValues) throw std::runtime_error(file + ": more than " + std::to_string(kMaxWireValues) + " values");
  const auto copy = [&](Name* to, const std::string& from) {
    if (from.size() >= to->size()) throw std::runtime_error(file + ": name too long: " + from);
    std::memcpy(to->data(), from.c_str(), from.size() + 1);
  };
  Value& v = values[n];
  copy(&v.element, w.element);
  copy(&v.member, w.member);
  copy(&v.tag, w.tag);
  v.type = w.type;
  v.holdon = w.holdon;
  int member = 0;
  v.binding = bind(side, w, &member);
  v.member_index = static_cast<std::uint8_t>(member);
  if (n_elements == 0 || std::strcmp(elements[n_elements - 1].name.data(), v.element.data()) != 0) {
    Element& e = elements[n_elements++];
    e.name = v.element;
    e.first = n;
    e.text = w.member.empty();
  }
  ++elements[n_elements - 1].count;
  ++n;
}

const char* Layout::value_tag(Side side, int k) const { return (side == Side::kSend ? send_ : receive_)[k].tag.data(); }

const char* Layout::value_name(Side side, int k) const {
  const Value& v = (side == Side::kSend ? send_ : receive_)[k];
  return v.member[0] ? v.member.data() : v.element.data();
}

bool Layout::corrects_axis(int axis) const {
  const Binding b = axis < kValues ? Binding::kAxisCorrection : Binding::kExternalCorrection;
  for (int k = 0; k < n_receive_; ++k)
    if (receive_[k].binding == b && receive_[k].member_index == axis % kValues) return true;
  return false;
}

bool Layout::corrects_cartesian() const {
  for (int k = 0; k < n_receive_; ++k)
    if (receive_[k].binding == Binding::kCartesianCorrection) return true;
  return false;
}

const Layout::Element* Layout::find(const std::array<Element, kMaxWireValues>& elements, int n,
                                    std::string_view name) const {
  for (int k = 0; k < n; ++k)
    if (name == elements[k].name.data()) return &elements[k];
  return nullptr;
}

// Walks a message's tags: the root must be `root` (and, with a sentype, carry
// it); every element of `side` is read into out->data, others are counted.
template <typename Message>
ParseStatus Layout::read(std::string_view datagram, const char* root, std::string_view sentype, Side side,
                         Message* out) const {
  *out = Message{};
  if (datagram.size() > kMaxDatagram) return ParseStatus::kTooLong;
  if (datagram.substr(0, 3) == "\xEF\xBB\xBF") datagram.remove_prefix(3);  // a UTF-8 byte order mark
  if (blank(datagram)) return ParseStatus::kEmpty;
  const auto& values = side == Side::kSend ? send_ : receive_;
  const auto& elements = side == Side::kSend ? send_elements_ : receive_elements_;
  const int n_elements = side == Side::kSend ? n_send_elements_ : n_receive_elements_;
  Scanner scan(datagram);
  Scanner::Tag t;
  if (!scan.next(&t)) return scan.too_many() ? ParseStatus::kTooManyValues : ParseStatus::kMalformed;
  if (t.closing || t.name != root) return ParseStatus::kWrongRoot;
  if (!sentype.empty() && attribute(t, "Type", true) != sentype) return ParseStatus::kWrongRoot;
  if (t.self_closing) return ParseStatus::kNoIpoc;
  bool has_ipoc = false, closed = false;
  int depth = 1;  // elements inside a declared one (nested user data) are skipped whole
  while (scan.next(&t)) {
    if (t.closing) {
      if (--depth == 0 && t.name == root) closed = true;
      continue;
    }
    if (closed) return ParseStatus::kMalformed;  // something after </root>
    if (!t.self_closing) ++depth;
    if (depth > (t.self_closing ? 1 : 2)) continue;
    if (t.name == "IPOC") {
      if (!to_u64(t.text, &out->ipoc)) return ParseStatus::kMalformed;
      has_ipoc = true;
      continue;
    }
    const Element* e = find(elements, n_elements, t.name);
    if (!e) {
      ++out->undeclared;
      continue;
    }
    if (e->text) {
      out->undeclared += t.n_attributes;
      const Value& v = values[e->first];
      if (!read_value(t.text, v.type, &out->data.value[e->first])) return ParseStatus::kMalformed;
      out->data.present[e->first] = true;
      continue;
    }
    if (t.n_attributes > e->count) return ParseStatus::kTooManyValues;
    if (!blank(t.text)) ++out->undeclared;
    for (int a = 0; a < t.n_attributes; ++a) {
      int k = e->first;
      while (k < e->first + e->count && t.attributes[a].name != values[k].member.data()) ++k;
      if (k == e->first + e->count) {
        ++out->undeclared;
        continue;
      }
      if (!read_value(t.attributes[a].value, values[k].type, &out->data.value[k])) return ParseStatus::kMalformed;
      out->data.present[k] = true;
    }
  }
  if (scan.too_many()) return ParseStatus::kTooManyValues;
  if (!scan.ok() || !closed) return ParseStatus::kMalformed;
  return has_ipoc ? ParseStatus::kOk : ParseStatus::kNoIpoc;
}

ParseStatus Layout::parse_robot(std::string_view datagram, RobotMessage* out) const {
  const ParseStatus status = read(datagram, "Rob", {}, Side::kSend, out);
  for (int k = 0; k < n_send_; ++k) {
    if (!out->data.present[k]) continue;
    const double value = out->data.value[k];
    if (send_[k].binding == Binding::kDelay) {
      // A count (KRL's INT): out of its range is as malformed as a bad number, and
      // the range check comes first, for a cast of a double out of range is undefined.
      if (!(std::abs(value) <= kMaxDelay)) return ParseStatus::kMalformed;
      out->delay = std::lround(value);
      out->has_delay = true;
    } else if (Values* v = robot_values(out, send_[k].binding)) {
      v->v[send_[k].member_index] = value;
      v->present = true;
    }
  }
  return status;
}

ParseStatus Layout::parse_sensor(std::string_view datagram, SensorMessage* out) const {
  return parse_sensor_as(datagram, sentype_.data(), out);
}

ParseStatus Layout::parse_sensor_as(std::string_view datagram, std::string_view sentype, SensorMessage* out) const {
  const ParseStatus status = read(datagram, "Sen", sentype, Side::kReceive, out);
  bind_sensor(out);
  for (Values* v : {&out->ak, &out->ek, &out->rk}) v->present = false;
  for (int k = 0; k < n_receive_; ++k)
    if (out->data.present[k])
      if (Values* v = sensor_values(out, receive_[k].binding)) v->present = true;
  return status;
}

void Layout::bind_sensor(SensorMessage* m) const {
  m->stop = false;
  for (int k = 0; k < n_receive_; ++k) {
    const double value = m->data.value[k];
    if (receive_[k].binding == Binding::kStop) m->stop = m->stop || value != 0;
    else if (Values* v = sensor_values(m, receive_[k].binding)) v->v[receive_[k].member_index] = value;
  }
}

template <typename Fill>
size_t Layout::write(const char* open, const char* root, std::uint64_t ipoc, Side side, Fill fill, char* buffer,
                     size_t capacity) const {
  const auto& values = side == Side::kSend ? send_ : receive_;
  const auto& elements = side == Side::kSend ? send_elements_ : receive_elements_;
  const int n_elements = side == Side::kSend ? n_send_elements_ : n_receive_elements_;
  Writer w(buffer, capacity);
  w.put("%s", open);
  for (int e = 0; e < n_elements; ++e) {
    const Element& element = elements[e];
    if (element.text) {
      const Value& v = values[element.first];
      w.put("<%s>", element.name.data());
      w.number(fill(element.first), v.type);
      w.put("</%s>", element.name.data());
      continue;
    }
    w.put("<%s", element.name.data());
    for (int k = element.first; k < element.first + element.count; ++k) {
      w.put(" %s=\"", values[k].member.data());
      w.number(fill(k), values[k].type);
      w.put("\"");
    }
    w.put("/>");
  }
  w.put("<IPOC>%llu</IPOC></%s>", static_cast<unsigned long long>(ipoc), root);
  return w.done();
}

size_t Layout::write_robot(const RobotMessage& m, char* buffer, size_t capacity) const {
  const auto fill = [&](int k) {
    const Value& v = send_[k];
    if (v.binding == Binding::kDelay) return static_cast<double>(m.delay);
    if (const Values* values = robot_values(&m, v.binding)) return values->v[v.member_index];
    return m.data.value[k];
  };
  return write("<Rob Type=\"KUKA\">", "Rob", m.ipoc, Side::kSend, fill, buffer, capacity);
}

size_t Layout::write_sensor(const SensorMessage& m, char* buffer, size_t capacity) const {
  const auto fill = [&](int k) {
    const Value& v = receive_[k];
    if (v.binding == Binding::kStop) return m.stop ? 1.0 : 0.0;
    if (const Values* values = sensor_values(&m, v.binding)) return values->v[v.member_index];
    return m.data.value[k];
  };
  char open[96];
  std::snprintf(open, sizeof open, "<Sen Type=\"%s\">", sentype_.data());
  return write(open, "Sen", m.ipoc, Side::kReceive, fill, buffer, capacity);
}

}  // namespace twin::rsi
