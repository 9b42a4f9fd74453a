// Config files written in a test: shared by the message tests and the fuzz tests,
// which are also built on their own under the sanitizers.
#pragma once

#include <string>

namespace twin::rsi {

inline std::string example_config() { return std::string(TWIN_RSI_CONFIG_DIR) + "/rsi_ethernet.xml"; }

// A config of one's own: head, SEND and RECEIVE elements.
inline std::string config_with(const std::string& send, const std::string& receive,
                               const std::string& onlysend = "FALSE") {
  return "<ROOT><CONFIG><IP_NUMBER>127.0.0.1</IP_NUMBER><PORT>49152</PORT><SENTYPE>Cell</SENTYPE><ONLYSEND>" + onlysend +
         "</ONLYSEND></CONFIG><SEND><ELEMENTS>" + send + "</ELEMENTS></SEND><RECEIVE><ELEMENTS>" + receive +
         "</ELEMENTS></RECEIVE></ROOT>";
}
inline std::string element(const std::string& tag, const std::string& type, const std::string& indx, int holdon = 0) {
  return "<ELEMENT TAG=\"" + tag + "\" TYPE=\"" + type + "\" INDX=\"" + indx + "\" HOLDON=\"" + std::to_string(holdon) +
         "\"/>";
}

}  // namespace twin::rsi
