#include "twin/rsi/config.hpp"

#include <tinyxml2.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "twin/core/checked_input.hpp"

namespace twin::rsi {
namespace {

[[noreturn]] void fail(const std::string& label, int line, const std::string& what) {
  throw std::runtime_error(label + ":" + std::to_string(line) + ": " + what);
}

const tinyxml2::XMLElement* child(const tinyxml2::XMLElement* parent, const char* name, const std::string& label) {
  const tinyxml2::XMLElement* e = parent->FirstChildElement(name);
  if (!e) fail(label, parent->GetLineNum(), std::string("<") + parent->Name() + "> has no <" + name + ">");
  return e;
}

std::string text_of(const tinyxml2::XMLElement* e) {
  const char* t = e->GetText();
  std::string s = t ? t : "";
  const auto first = s.find_first_not_of(" \t\r\n"), last = s.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? "" : s.substr(first, last - first + 1);
}

bool is_name_start(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool is_name_char(char c) { return is_name_start(c) || (c >= '0' && c <= '9') || c == '-'; }
// An element or attribute name as RSI messages use them (ASCII letters, digits,
// _ and -): an element's starts as XML's must; an attribute's may be a number, as
// RSI writes channel members (<GPIO 01=".." 02=".."/>).
bool is_xml_name(const std::string& s, bool member = false) {
  if (s.empty() || (!member && !is_name_start(s[0]))) return false;
  for (char c : s)
    if (!is_name_char(c)) return false;
  return true;
}

bool parse_type(const std::string& text, ValueType* type) {
  static const std::pair<const char*, ValueType> types[] = {
      {"DOUBLE", ValueType::kDouble}, {"LONG", ValueType::kLong}, {"BOOL", ValueType::kBool}, {"STRING", ValueType::kString}};
  for (const auto& [name, value] : types)
    if (text == name) return *type = value, true;
  return false;
}

// The controller's internal values (TAG "DEF_<name>"), the element each becomes
// and its members; "" = the element's text.
struct Internal {
  const char* name;
  const char* element;
  std::vector<std::string> members;
  bool send, receive;  // on which side RSI offers it
};
const std::vector<Internal>& internals() {
  static const std::vector<Internal> table = [] {
    const std::vector<std::string> cartesian = {"X", "Y", "Z", "A", "B", "C"};
    const std::vector<std::string> axes = {"A1", "A2", "A3", "A4", "A5", "A6"};
    const std::vector<std::string> external = {"E1", "E2", "E3", "E4", "E5", "E6"};
    std::vector<Internal> t = {{"RIst", "RIst", cartesian, true, false},  {"RSol", "RSol", cartesian, true, false},
                               {"AIPos", "AIPos", axes, true, false},     {"ASPos", "ASPos", axes, true, false},
                               {"EIPos", "EIPos", external, true, false}, {"ESPos", "ESPos", external, true, false},
                               {"MACur", "MACur", axes, true, false},     {"MECur", "MECur", external, true, false},
                               {"Delay", "Delay", {"D"}, true, false},    {"EStr", "EStr", {""}, false, true}};
    // The technology parameters of function generators 1..6: Tech.Cn (to the
    // sensor) and Tech.Tn (from it), ten values each, C11..C110.
    static const std::vector<std::string> names = [] {
      std::vector<std::string> n;
      for (const char* kind : {"C", "T"})
        for (int g = 1; g <= 6; ++g) n.push_back(std::string("Tech.") + kind + std::to_string(g));
      return n;
    }();
    for (const std::string& name : names) {
      std::vector<std::string> members;
      for (int k = 1; k <= 10; ++k) members.push_back(name.substr(5) + std::to_string(k));
      t.push_back({name.c_str(), "Tech", members, true, true});
    }
    return t;
  }();
  return table;
}

}  // namespace

const char* to_string(ValueType type) {
  switch (type) {
    case ValueType::kDouble: return "DOUBLE";
    case ValueType::kLong: return "LONG";
    case ValueType::kBool: return "BOOL";
    case ValueType::kString: return "STRING";
  }
  return "?";
}

std::vector<WireValue> wire_values(const RsiConfig& config, Side side) {
  std::vector<WireValue> values;
  for (const ConfigElement& e : side == Side::kSend ? config.send : config.receive) {
    if (e.tag.rfind("DEF_", 0) == 0) {
      const std::string name = e.tag.substr(4);
      const Internal* found = nullptr;
      for (const Internal& i : internals())
        if (name == i.name && (side == Side::kSend ? i.send : i.receive)) found = &i;
      if (!found) {
        std::string known;
        for (const Internal& i : internals())
          if ((side == Side::kSend ? i.send : i.receive) && std::string(i.name).rfind("Tech.", 0) != 0)
            known += std::string(known.empty() ? "" : ", ") + "DEF_" + i.name;
        fail(config.file, e.line, "TAG " + e.tag + ": not an internal value RSI " +
                                      (side == Side::kSend ? "sends" : "receives") + " (known: " + known +
                                      ", DEF_Tech.C1..C6, DEF_Tech.T1..T6)");
      }
      for (const std::string& member : found->members) values.push_back({found->element, member, e.type, e.holdon, e.tag});
      continue;
    }
    const auto dot = e.tag.find('.');
    values.push_back({e.tag.substr(0, dot), dot == std::string::npos ? "" : e.tag.substr(dot + 1), e.type, e.holdon, e.tag});
  }
  return values;
}

RsiConfig parse_config(const std::string& text, const std::string& label) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.c_str(), text.size()) != tinyxml2::XML_SUCCESS)
    fail(label, doc.ErrorLineNum(), std::string("not well-formed XML: ") + doc.ErrorName());
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "ROOT") fail(label, root ? root->GetLineNum() : 1, "expected <ROOT>");
  RsiConfig c;
  c.file = label;
  const tinyxml2::XMLElement* config = child(root, "CONFIG", label);
  c.ip = text_of(child(config, "IP_NUMBER", label));
  const tinyxml2::XMLElement* port = child(config, "PORT", label);
  const std::string port_text = text_of(port);
  char* end = nullptr;
  const long p = std::strtol(port_text.c_str(), &end, 10);
  if (port_text.empty() || *end != '\0' || p < 1 || p > 65535)
    fail(label, port->GetLineNum(), "PORT: expected 1..65535, got \"" + port_text + "\"");
  c.port = static_cast<int>(p);
  c.sentype = text_of(child(config, "SENTYPE", label));
  if (c.sentype.empty()) fail(label, config->GetLineNum(), "SENTYPE: empty");
  if (const tinyxml2::XMLElement* only = config->FirstChildElement("ONLYSEND")) {
    const std::string v = text_of(only);
    if (v != "TRUE" && v != "FALSE") fail(label, only->GetLineNum(), "ONLYSEND: expected TRUE or FALSE, got \"" + v + "\"");
    c.only_send = v == "TRUE";
  }
  for (const Side side : {Side::kSend, Side::kReceive}) {
    const char* section = side == Side::kSend ? "SEND" : "RECEIVE";
    std::vector<ConfigElement>& list = side == Side::kSend ? c.send : c.receive;
    std::vector<int> channel_line(kMaxChannels + 1, 0);
    const tinyxml2::XMLElement* elements = child(child(root, section, label), "ELEMENTS", label);
    for (const tinyxml2::XMLElement* e = elements->FirstChildElement("ELEMENT"); e; e = e->NextSiblingElement("ELEMENT")) {
      ConfigElement r;
      r.line = e->GetLineNum();
      const char* tag = e->Attribute("TAG");
      if (!tag || !*tag) fail(label, r.line, std::string("<ELEMENT> in ") + section + " has no TAG");
      r.tag = tag;
      const bool internal = r.tag.rfind("DEF_", 0) == 0;
      const auto dot = r.tag.find('.');
      const std::string element = r.tag.substr(0, dot), member = dot == std::string::npos ? "" : r.tag.substr(dot + 1);
      if (!is_xml_name(element) || (dot != std::string::npos && !is_xml_name(member, true)))
        fail(label, r.line, "TAG " + r.tag + ": expected NAME or NAME.MEMBER (letters, digits, _, -; NAME starting with "
                                               "a letter or _)");
      const std::string type = e->Attribute("TYPE") ? e->Attribute("TYPE") : "";
      if (!parse_type(type, &r.type))
        fail(label, r.line, "TYPE of " + r.tag + ": expected DOUBLE, LONG, BOOL or STRING, got \"" + type + "\"");
      const std::string indx = e->Attribute("INDX") ? e->Attribute("INDX") : "";
      if (indx == "INTERNAL") {
        if (!internal) fail(label, r.line, "INDX of " + r.tag + ": INTERNAL is for the controller's DEF_ values only");
      } else if (!internal) {
        if (e->QueryIntAttribute("INDX", &r.index) != tinyxml2::XML_SUCCESS || r.index < 1 || r.index > kMaxChannels)
          fail(label, r.line, "INDX of " + r.tag + ": expected a channel 1.." + std::to_string(kMaxChannels) + ", got \"" +
                                  indx + "\"");
        if (channel_line[r.index] != 0)
          fail(label, r.line, "INDX " + std::to_string(r.index) + " of " + r.tag + ": already used on line " +
                                  std::to_string(channel_line[r.index]));
        channel_line[r.index] = r.line;
      }
      int holdon = 0;
      if (e->Attribute("HOLDON") &&
          (e->QueryIntAttribute("HOLDON", &holdon) != tinyxml2::XML_SUCCESS || (holdon != 0 && holdon != 1)))
        fail(label, r.line, "HOLDON of " + r.tag + ": expected 0 or 1");
      r.holdon = holdon != 0;
      for (const ConfigElement& before : list)
        if (before.tag == r.tag) fail(label, r.line, "TAG " + r.tag + ": already declared on line " + std::to_string(before.line));
      list.push_back(r);
    }
  }
  if (c.receive.empty() && !c.only_send) fail(label, root->GetLineNum(), "RECEIVE lists no ELEMENT");
  // The DEF_ names, and one element's members of one kind: checked by expanding.
  for (const Side side : {Side::kSend, Side::kReceive}) {
    const std::vector<WireValue> values = wire_values(c, side);
    for (size_t a = 0; a < values.size(); ++a)
      for (size_t b = 0; b < a; ++b)
        if (values[a].element == values[b].element &&
            (values[a].member == values[b].member || values[a].member.empty() != values[b].member.empty())) {
          int line = 0;
          for (const ConfigElement& e : side == Side::kSend ? c.send : c.receive)
            if (e.tag == values[a].tag) line = e.line;
          fail(label, line, values[a].tag + " and " + values[b].tag + " declare the same value of <" + values[a].element +
                                "> twice, or it both with members and as text");
        }
  }
  return c;
}

RsiConfig read_config(const std::string& path) {
  return parse_config(core::read_file(path, core::kMaxConfigBytes, "RSI config file"), path);
}

RsiConfig read_config_or_example(const std::string& path) {
  return path.empty() ? parse_config(example_config_text(), "the built-in rsi_ethernet.xml") : read_config(path);
}

}  // namespace twin::rsi
