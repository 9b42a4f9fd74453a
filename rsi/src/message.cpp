#include "twin/rsi/message.hpp"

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
    const std::uint64_t next = v * 10 + static_cast<std::uint64_t>(c - '0');
    if (next < v) return false;
    v = next;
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
    std::array<Attribute, 16> attributes;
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
      if (t->n_attributes < static_cast<int>(t->attributes.size()))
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

 private:
  bool bad() {
    ok_ = false;
    return false;
  }
  std::string_view s_;
  size_t i_ = 0;
  int depth_ = 0;
  bool ok_ = true;
};

std::string_view attribute(const Scanner::Tag& t, std::string_view name, bool ignore_case = false) {
  for (int k = 0; k < t.n_attributes; ++k)
    if (ignore_case ? iequals(t.attributes[k].name, name) : t.attributes[k].name == name) return t.attributes[k].value;
  return {};
}

// A1..A6 / E1..E6 / X Y Z A B C into `out`; false on a bad number.
bool read_values(const Scanner::Tag& t, const char* const* names, Values* out) {
  for (int k = 0; k < kValues; ++k) {
    const std::string_view text = attribute(t, names[k]);
    if (text.empty()) continue;
    if (!to_double(text, &out->v[k])) return false;
  }
  out->present = true;
  return true;
}

const char* const kCartesian[kValues] = {"X", "Y", "Z", "A", "B", "C"};
const char* const kAxes[kValues] = {"A1", "A2", "A3", "A4", "A5", "A6"};
const char* const kExternal[kValues] = {"E1", "E2", "E3", "E4", "E5", "E6"};

bool blank(std::string_view s) {
  for (char c : s)
    if (!is_space(c)) return false;
  return true;
}

// Walks a message's tags: the root must be `root` (and, with a sentype, carry
// it), `element` gets every element inside it.
template <typename Element>
ParseStatus walk(std::string_view datagram, const char* root, std::string_view sentype, std::uint64_t* ipoc,
                 Element element) {
  if (datagram.size() > kMaxDatagram) return ParseStatus::kTooLong;
  if (blank(datagram)) return ParseStatus::kEmpty;
  Scanner scan(datagram);
  Scanner::Tag t;
  if (!scan.next(&t)) return ParseStatus::kMalformed;
  if (t.closing || t.name != root) return ParseStatus::kWrongRoot;
  if (!sentype.empty() && attribute(t, "Type", true) != sentype) return ParseStatus::kWrongRoot;
  if (t.self_closing) return ParseStatus::kNoIpoc;
  bool has_ipoc = false, closed = false;
  while (scan.next(&t)) {
    if (t.closing) {
      if (t.name == root) closed = true;
      continue;
    }
    if (closed) return ParseStatus::kMalformed;  // something after </root>
    if (t.name == "IPOC") {
      if (!to_u64(t.text, ipoc)) return ParseStatus::kMalformed;
      has_ipoc = true;
    } else if (!element(t)) {
      return ParseStatus::kMalformed;
    }
  }
  if (!scan.ok() || !closed) return ParseStatus::kMalformed;
  return has_ipoc ? ParseStatus::kOk : ParseStatus::kNoIpoc;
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
  size_t done() const { return ok_ ? len_ : 0; }

 private:
  char* b_;
  size_t cap_, len_ = 0;
  bool ok_ = true;
};

void put_values(Writer* w, const char* element, const char* const* names, const Values& v, std::uint8_t mask) {
  w->put("<%s", element);
  for (int k = 0; k < kValues; ++k)
    if (mask & (1u << k)) w->put(" %s=\"%.6f\"", names[k], v.v[k]);
  w->put("/>");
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
  }
  return "?";
}

ParseStatus parse_robot_message(std::string_view datagram, RobotMessage* out) {
  *out = RobotMessage{};
  return walk(datagram, "Rob", {}, &out->ipoc, [out](const Scanner::Tag& t) {
    if (t.name == "RIst") return read_values(t, kCartesian, &out->rist);
    if (t.name == "RSol") return read_values(t, kCartesian, &out->rsol);
    if (t.name == "AIPos") return read_values(t, kAxes, &out->aipos);
    if (t.name == "ASPos") return read_values(t, kAxes, &out->aspos);
    if (t.name == "EIPos") return read_values(t, kExternal, &out->eipos);
    if (t.name == "ESPos") return read_values(t, kExternal, &out->espos);
    if (t.name == "Delay") {
      double d = 0;
      const std::string_view text = attribute(t, "D");
      if (!text.empty() && !to_double(text, &d)) return false;
      out->delay = static_cast<long>(d);
      out->has_delay = true;
    }
    return true;  // elements we do not know (user data) are skipped
  });
}

ParseStatus parse_sensor_message(std::string_view datagram, std::string_view sentype, SensorMessage* out) {
  *out = SensorMessage{};
  return walk(datagram, "Sen", sentype, &out->ipoc, [out](const Scanner::Tag& t) {
    if (t.name == "AK") return read_values(t, kAxes, &out->ak);
    if (t.name == "EK") return read_values(t, kExternal, &out->ek);
    if (t.name == "Stop") {
      double v = 0;
      if (!to_double(t.text, &v)) return false;
      out->stop = v != 0;
    }
    return true;
  });
}

Layout::Layout(const RsiConfig& config) {
  if (config.sentype.size() >= sentype_.size()) throw std::runtime_error(config.file + ": SENTYPE too long");
  std::memcpy(sentype_.data(), config.sentype.c_str(), config.sentype.size() + 1);
  auto add = [&](std::array<Item, kMaxFields>& items, int& n, const Item& item) {
    if (n == kMaxFields) throw std::runtime_error(config.file + ": more than 32 fields");
    items[n++] = item;
  };
  for (const std::string& tag : config.send) {
    static const std::pair<const char*, Field> known[] = {{"DEF_RIst", Field::kRIst},   {"DEF_RSol", Field::kRSol},
                                                          {"DEF_AIPos", Field::kAIPos}, {"DEF_ASPos", Field::kASPos},
                                                          {"DEF_EIPos", Field::kEIPos}, {"DEF_ESPos", Field::kESPos},
                                                          {"DEF_Delay", Field::kDelay}};
    bool found = false;
    for (const auto& [name, field] : known)
      if (tag == name) {
        add(send_, n_send_, Item{field, {}, 0x3f});
        found = true;
      }
    // Other SEND tags (user signals, tech parameters) carry data we do not model.
    (void)found;
  }
  for (const ReceiveElement& r : config.receive) {
    const auto dot = r.tag.find('.');
    const std::string element = r.tag.substr(0, dot), member = dot == std::string::npos ? "" : r.tag.substr(dot + 1);
    if (element == "AK" || element == "EK") {
      const char* const* names = element == "AK" ? kAxes : kExternal;
      int k = 0;
      while (k < kValues && member != names[k]) ++k;
      if (k == kValues) throw std::runtime_error(config.file + ": RECEIVE tag " + r.tag + ": unknown member");
      const Field f = element == "AK" ? Field::kAK : Field::kEK;
      int existing = -1;
      for (int i = 0; i < n_receive_; ++i)
        if (receive_[i].field == f) existing = i;
      if (existing < 0) add(receive_, n_receive_, Item{f, {}, 0});
      receive_[existing < 0 ? n_receive_ - 1 : existing].mask |= static_cast<std::uint8_t>(1u << k);
    } else if (element == "Stop") {
      add(receive_, n_receive_, Item{Field::kStop, {}, 0});
    } else {
      Item item{Field::kOther, {}, 0};
      if (element.size() >= item.name.size()) throw std::runtime_error(config.file + ": RECEIVE tag too long: " + r.tag);
      std::memcpy(item.name.data(), element.c_str(), element.size() + 1);
      bool seen = false;
      for (int i = 0; i < n_receive_; ++i) seen = seen || std::strcmp(receive_[i].name.data(), item.name.data()) == 0;
      if (!seen) add(receive_, n_receive_, item);
    }
  }
}

size_t Layout::write_robot(const RobotMessage& m, char* buffer, size_t capacity) const {
  Writer w(buffer, capacity);
  w.put("<Rob Type=\"KUKA\">");
  for (int i = 0; i < n_send_; ++i) {
    switch (send_[i].field) {
      case Field::kRIst: put_values(&w, "RIst", kCartesian, m.rist, 0x3f); break;
      case Field::kRSol: put_values(&w, "RSol", kCartesian, m.rsol, 0x3f); break;
      case Field::kAIPos: put_values(&w, "AIPos", kAxes, m.aipos, 0x3f); break;
      case Field::kASPos: put_values(&w, "ASPos", kAxes, m.aspos, 0x3f); break;
      case Field::kEIPos: put_values(&w, "EIPos", kExternal, m.eipos, 0x3f); break;
      case Field::kESPos: put_values(&w, "ESPos", kExternal, m.espos, 0x3f); break;
      case Field::kDelay: w.put("<Delay D=\"%ld\"/>", m.delay); break;
      default: break;
    }
  }
  w.put("<IPOC>%llu</IPOC></Rob>", static_cast<unsigned long long>(m.ipoc));
  return w.done();
}

size_t Layout::write_sensor(const SensorMessage& m, char* buffer, size_t capacity) const {
  Writer w(buffer, capacity);
  w.put("<Sen Type=\"%s\">", sentype_.data());
  for (int i = 0; i < n_receive_; ++i) {
    const Item& item = receive_[i];
    switch (item.field) {
      case Field::kAK: put_values(&w, "AK", kAxes, m.ak, item.mask); break;
      case Field::kEK: put_values(&w, "EK", kExternal, m.ek, item.mask); break;
      case Field::kStop: w.put("<Stop>%d</Stop>", m.stop ? 1 : 0); break;
      case Field::kOther: w.put("<%s>0</%s>", item.name.data(), item.name.data()); break;
      default: break;
    }
  }
  w.put("<IPOC>%llu</IPOC></Sen>", static_cast<unsigned long long>(m.ipoc));
  return w.done();
}

}  // namespace twin::rsi
