// The RSI Ethernet configuration file, as the KR C4's RSI object reads it from
// its SensorInterface folder (example: rsi/config/rsi_ethernet.xml):
//
//   <ROOT>
//     <CONFIG> <IP_NUMBER> <PORT> <SENTYPE> <ONLYSEND> </CONFIG>
//     <SEND><ELEMENTS><ELEMENT TAG="DEF_AIPos" TYPE="DOUBLE" INDX="INTERNAL" .../></ELEMENTS></SEND>
//     <RECEIVE><ELEMENTS><ELEMENT TAG="AK.A1" TYPE="DOUBLE" INDX="1" HOLDON="1"/>...</ELEMENTS></RECEIVE>
//   </ROOT>
//
// SEND lists what the robot puts in its <Rob> message (in that order, <IPOC>
// last); RECEIVE what it expects back in <Sen>. Both sides of our protocol code
// take their field lists from here, so a real cell's file works unchanged.
#pragma once

#include <string>
#include <vector>

namespace twin::rsi {

struct ReceiveElement {
  std::string tag;     // "AK.A1", "EK.E1", "Stop", ...
  std::string type;    // "DOUBLE", "BOOL", "LONG"
  int index = 0;       // the RSI object's output channel
  bool holdon = false; // keep the last value when a packet is late
};

struct RsiConfig {
  std::string ip;      // the sensor's address the robot sends to
  int port = 0;
  std::string sentype; // must match <Sen Type="...">
  bool only_send = false;
  std::vector<std::string> send;  // SEND tags, e.g. "DEF_AIPos", "DEF_Delay"
  std::vector<ReceiveElement> receive;
  std::string file;    // where it was read from, for messages
};

// Throws std::runtime_error("<file>:<line>: <what>") for a file that is not
// well-formed XML, lacks a required element, or has a bad value.
RsiConfig read_config(const std::string& path);
// The same from text (`label` names it in errors).
RsiConfig parse_config(const std::string& text, const std::string& label);

// config/rsi_ethernet.xml as shipped (this cell, with E1), built into the program.
const char* example_config_text();
// `path`, or the built-in example when it is empty.
RsiConfig read_config_or_example(const std::string& path);

}  // namespace twin::rsi
