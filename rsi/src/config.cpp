#include "twin/rsi/config.hpp"

#include <tinyxml2.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

}  // namespace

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
  for (const char* section : {"SEND", "RECEIVE"}) {
    const tinyxml2::XMLElement* elements = child(child(root, section, label), "ELEMENTS", label);
    for (const tinyxml2::XMLElement* e = elements->FirstChildElement("ELEMENT"); e; e = e->NextSiblingElement("ELEMENT")) {
      const char* tag = e->Attribute("TAG");
      if (!tag || !*tag) fail(label, e->GetLineNum(), std::string("<ELEMENT> in ") + section + " has no TAG");
      if (std::string(section) == "SEND") {
        c.send.push_back(tag);
        continue;
      }
      ReceiveElement r;
      r.tag = tag;
      r.type = e->Attribute("TYPE") ? e->Attribute("TYPE") : "";
      if (r.type != "DOUBLE" && r.type != "BOOL" && r.type != "LONG")
        fail(label, e->GetLineNum(), std::string("TYPE of ") + tag + ": expected DOUBLE, BOOL or LONG, got \"" + r.type + "\"");
      if (e->QueryIntAttribute("INDX", &r.index) != tinyxml2::XML_SUCCESS || r.index < 1)
        fail(label, e->GetLineNum(), std::string("INDX of ") + tag + ": expected a positive channel number");
      int holdon = 0;
      if (e->Attribute("HOLDON") && e->QueryIntAttribute("HOLDON", &holdon) != tinyxml2::XML_SUCCESS)
        fail(label, e->GetLineNum(), std::string("HOLDON of ") + tag + ": expected 0 or 1");
      r.holdon = holdon != 0;
      c.receive.push_back(r);
    }
  }
  if (c.receive.empty() && !c.only_send) fail(label, root->GetLineNum(), "RECEIVE lists no ELEMENT");
  return c;
}

RsiConfig read_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path);
}

RsiConfig read_config_or_example(const std::string& path) {
  return path.empty() ? parse_config(example_config_text(), "the built-in rsi_ethernet.xml") : read_config(path);
}

}  // namespace twin::rsi
