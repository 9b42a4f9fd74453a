// RSI messages: what real controllers send is understood, what we write is
// compact and exact, bad datagrams are refused with a status, the config file is
// read with its errors located (the seeded fuzz: fuzz_test.cpp).
#include <gtest/gtest.h>

#include <string>

#include "allocation_counter.hpp"
#include "config_text.hpp"
#include "twin/rsi/config.hpp"
#include "twin/rsi/message.hpp"

namespace twin::rsi {
namespace {


TEST(RsiConfig, TheExampleConfigOfThisCell) {
  const RsiConfig c = read_config(example_config());
  EXPECT_EQ(c.port, 49152);
  EXPECT_EQ(c.sentype, "TwinKR210");
  EXPECT_EQ(c.send.front().tag, "DEF_RIst");
  ASSERT_EQ(c.receive.size(), 8u);
  EXPECT_EQ(c.receive[6].tag, "EK.E1");
  EXPECT_TRUE(c.receive[0].holdon);
  EXPECT_FALSE(c.receive[7].holdon);
}

TEST(RsiConfig, ErrorsNameTheFileAndLine) {
  auto refused = [](const std::string& text, const std::string& where, const std::string& word) {
    try {
      parse_config(text, "cfg.xml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("cfg.xml:" + where, 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  const std::string head = "<ROOT>\n<CONFIG><IP_NUMBER>1.2.3.4</IP_NUMBER>\n";
  const std::string tail = "<SEND><ELEMENTS/></SEND><RECEIVE><ELEMENTS><ELEMENT TAG=\"AK.A1\" TYPE=\"DOUBLE\" INDX=\"1\"/>"
                           "</ELEMENTS></RECEIVE></ROOT>";
  refused(head + "<PORT>99999</PORT><SENTYPE>X</SENTYPE></CONFIG>" + tail, "3", "PORT");
  refused(head + "<PORT>49152</PORT></CONFIG>" + tail, "2", "SENTYPE");
  refused(head + "<PORT>49152</PORT><SENTYPE>X</SENTYPE></CONFIG>\n<SEND><ELEMENTS/></SEND><RECEIVE><ELEMENTS>"
                 "<ELEMENT TAG=\"AK.A1\" TYPE=\"FLOAT\" INDX=\"1\"/></ELEMENTS></RECEIVE></ROOT>",
          "4", "TYPE");
  refused("<ROOT><CONFIG>", "1", "XML");
  EXPECT_THROW(read_config(example_config() + ".missing"), std::runtime_error);
}

TEST(RsiMessage, ReadsWhatControllersSend) {
  // Type or TYPE, whitespace and newlines, a prolog, a comment, unknown elements,
  // any order.
  const std::string rob =
      "<?xml version=\"1.0\"?>\n<Rob TYPE=\"KUKA\">\r\n  <!-- user data -->\n"
      "  <Delay D=\"2\"/>\n  <AIPos A1=\"0.0\" A2=\"-90.0\" A3=\"90.5\" A4=\"0\" A5=\"-45\" A6=\"1e-3\"/>\n"
      "  <Tech T21=\"1\" T22=\"2\"></Tech>\n  <EIPos E1=\"-3999.5\" E2=\"0\"/>\n"
      "  <RIst X=\"1000.1\" Y=\"-5\" Z=\"1500\" A=\"0\" B=\"90\" C=\"180\"/>\n  <IPOC> 5490274 </IPOC>\n</Rob>\n";
  RobotMessage m;
  ASSERT_EQ(parse_robot_message(rob, &m), ParseStatus::kOk);
  EXPECT_EQ(m.ipoc, 5490274u);
  EXPECT_TRUE(m.aipos.present);
  EXPECT_DOUBLE_EQ(m.aipos.v[1], -90.0);
  EXPECT_DOUBLE_EQ(m.aipos.v[5], 1e-3);
  EXPECT_DOUBLE_EQ(m.eipos.v[0], -3999.5);
  EXPECT_DOUBLE_EQ(m.rist.v[0], 1000.1);
  EXPECT_EQ(m.delay, 2);
  EXPECT_FALSE(m.aspos.present);
  EXPECT_EQ(parse_robot_message("  \r\n", &m), ParseStatus::kEmpty);
  EXPECT_EQ(parse_robot_message("", &m), ParseStatus::kEmpty);
}

TEST(RsiMessage, WritesCompactExactMessagesInTheConfigsOrder) {
  const Layout layout(read_config(example_config()));
  SensorMessage s;
  s.ak.v = {0.1, -0.2, 0.0000004, 12.3456785, 0, 0};
  s.ek.v[0] = -1.5;
  s.ipoc = 5490274;
  char buf[kMaxDatagram];
  const size_t n = layout.write_sensor(s, buf, sizeof buf);
  EXPECT_EQ(std::string(buf, n),
            "<Sen Type=\"TwinKR210\"><AK A1=\"0.100000\" A2=\"-0.200000\" A3=\"0.000000\" A4=\"12.345678\" "
            "A5=\"0.000000\" A6=\"0.000000\"/><EK E1=\"-1.500000\"/><Stop>0</Stop><IPOC>5490274</IPOC></Sen>");
  // Round trip through our own parser, as the fake robot reads it.
  SensorMessage back;
  ASSERT_EQ(parse_sensor_message(std::string_view(buf, n), "TwinKR210", &back), ParseStatus::kOk);
  EXPECT_EQ(back.ipoc, 5490274u);
  EXPECT_DOUBLE_EQ(back.ak.v[0], 0.1);
  EXPECT_DOUBLE_EQ(back.ek.v[0], -1.5);
  EXPECT_EQ(parse_sensor_message(std::string_view(buf, n), "Other", &back), ParseStatus::kWrongRoot);
  // The robot's message, in the SEND order, IPOC last.
  RobotMessage r;
  r.aipos.v = {1, 2, 3, 4, 5, 6};
  r.ipoc = 42;
  const size_t m = layout.write_robot(r, buf, sizeof buf);
  const std::string text(buf, m);
  EXPECT_LT(text.find("<RIst"), text.find("<AIPos"));
  EXPECT_LT(text.find("<AIPos"), text.find("<Delay"));
  EXPECT_NE(text.find("<IPOC>42</IPOC></Rob>"), std::string::npos);
  RobotMessage parsed;
  ASSERT_EQ(parse_robot_message(text, &parsed), ParseStatus::kOk);
  EXPECT_EQ(parsed.aipos.v, r.aipos.v);
  // Too small a buffer writes nothing usable.
  EXPECT_EQ(layout.write_sensor(s, buf, 40), 0u);
}

TEST(RsiMessage, RefusesBadDatagramsWithAStatus) {
  RobotMessage m;
  const std::string good = "<Rob Type=\"KUKA\"><AIPos A1=\"1\"/><IPOC>4</IPOC></Rob>";
  EXPECT_EQ(parse_robot_message(good, &m), ParseStatus::kOk);
  for (size_t cut = 1; cut < good.size(); ++cut)
    EXPECT_NE(parse_robot_message(good.substr(0, cut), &m), ParseStatus::kOk) << "truncated at " << cut;
  EXPECT_EQ(parse_robot_message(std::string(kMaxDatagram + 1, ' '), &m), ParseStatus::kTooLong);
  EXPECT_EQ(parse_robot_message("<Sen Type=\"X\"><IPOC>1</IPOC></Sen>", &m), ParseStatus::kWrongRoot);
  EXPECT_EQ(parse_robot_message("<Rob Type=\"KUKA\"><AIPos A1=\"1\"/></Rob>", &m), ParseStatus::kNoIpoc);
  EXPECT_EQ(parse_robot_message("<Rob><AIPos A1=\"one\"/><IPOC>4</IPOC></Rob>", &m), ParseStatus::kMalformed);
  EXPECT_EQ(parse_robot_message("<Rob><IPOC>-4</IPOC></Rob>", &m), ParseStatus::kMalformed);
  EXPECT_EQ(parse_robot_message("<Rob><AIPos A1=\"nan\"/><IPOC>4</IPOC></Rob>", &m), ParseStatus::kMalformed);
  EXPECT_EQ(parse_robot_message("<Rob><IPOC>4</IPOC></Rob><Rob>", &m), ParseStatus::kMalformed);
  EXPECT_EQ(parse_robot_message("garbage", &m), ParseStatus::kMalformed);
  // A Delay no long holds is refused, not converted (that would be undefined).
  EXPECT_EQ(parse_robot_message("<Rob><Delay D=\"1e30\"/><IPOC>4</IPOC></Rob>", &m), ParseStatus::kMalformed);
}

TEST(RsiMessage, TheCyclePathAllocatesNothing) {
  const Layout layout(read_config(example_config()));
  const std::string rob = "<Rob Type=\"KUKA\"><AIPos A1=\"1\" A2=\"2\"/><EIPos E1=\"3\"/><IPOC>9</IPOC></Rob>";
  char buf[kMaxDatagram];
  long allocations;
  {
    twin::testing::CountAllocations counting;
    for (int k = 0; k < 1000; ++k) {
      RobotMessage m;
      layout.parse_robot(rob, &m);
      SensorMessage s;
      s.ipoc = m.ipoc;
      const size_t n = layout.write_sensor(s, buf, sizeof buf);
      layout.parse_sensor(std::string_view(buf, n), &s);
    }
    allocations = counting.count();
  }
  EXPECT_EQ(allocations, 0);
}

TEST(RsiLayout, TheConfigsOwnTagNamesAreWrittenAndRead) {
  std::string receive;
  for (int k = 1; k <= 6; ++k) receive += element("AKorr.A" + std::to_string(k), "DOUBLE", std::to_string(k), 1);
  receive += element("Stop", "BOOL", "7") + element("DiO", "LONG", "8", 1) + element("DEF_EStr", "STRING", "INTERNAL");
  const RsiConfig config = parse_config(config_with(element("DEF_AIPos", "DOUBLE", "INTERNAL") +
                                                        element("GPIO.01", "BOOL", "1") + element("GPIO.02", "BOOL", "2") +
                                                        element("DEF_Tech.C1", "DOUBLE", "INTERNAL"),
                                                    receive),
                                        "own.xml");
  const Layout layout(config);
  EXPECT_TRUE(layout.corrects_axis(0));
  EXPECT_FALSE(layout.corrects_axis(6));
  SensorMessage sen;
  sen.ak.v[2] = -1.5;
  sen.ipoc = 77;
  char buf[kMaxDatagram];
  const std::string text(buf, layout.write_sensor(sen, buf, sizeof buf));
  EXPECT_NE(text.find("<AKorr A1=\"0.000000\" A2=\"0.000000\" A3=\"-1.500000\""), std::string::npos) << text;
  EXPECT_NE(text.find("<Stop>0</Stop><DiO>0</DiO><EStr></EStr>"), std::string::npos) << text;
  SensorMessage back;
  ASSERT_EQ(layout.parse_sensor(text, &back), ParseStatus::kOk) << text;
  EXPECT_EQ(back.ak.v[2], -1.5);
  EXPECT_EQ(back.undeclared, 0);
  // An <AK> the config does not declare never moves the robot: counted, ignored.
  SensorMessage foreign;
  ASSERT_EQ(layout.parse_sensor("<Sen Type=\"Cell\"><AK A1=\"5\"/><Stop>1</Stop><IPOC>77</IPOC></Sen>", &foreign),
            ParseStatus::kOk);
  EXPECT_EQ(foreign.ak.v[0], 0);
  EXPECT_FALSE(foreign.ak.present);
  EXPECT_EQ(foreign.undeclared, 1);
  EXPECT_TRUE(foreign.stop);
  RobotMessage rob;
  rob.aipos.v[0] = 12.5;
  // A user channel carries what the robot's side puts in it (digital I/O a test sets).
  for (int k = 0; k < layout.values(Side::kSend); ++k)
    if (std::string(layout.value_tag(Side::kSend, k)) == "GPIO.02") rob.data.value[k] = 1;
  const std::string robot_text(buf, layout.write_robot(rob, buf, sizeof buf));
  EXPECT_NE(robot_text.find("<GPIO 01=\"0\" 02=\"1\"/>"), std::string::npos) << robot_text;
  EXPECT_NE(robot_text.find("<Tech C11=\"0.000000\""), std::string::npos) << robot_text;
  RobotMessage read_back;
  ASSERT_EQ(layout.parse_robot(robot_text, &read_back), ParseStatus::kOk);
  EXPECT_EQ(read_back.aipos.v[0], 12.5);
}

TEST(RsiLayout, StopInEveryFormAndTooManyAttributes) {
  const Layout layout(read_config(example_config()));
  const auto stop_of = [&](const std::string& stop) {
    SensorMessage m;
    const ParseStatus st = layout.parse_sensor("<Sen Type=\"TwinKR210\">" + stop + "<IPOC>4</IPOC></Sen>", &m);
    return st == ParseStatus::kOk ? (m.stop ? 1 : 0) : -1;
  };
  EXPECT_EQ(stop_of("<Stop>1</Stop>"), 1);
  EXPECT_EQ(stop_of("<Stop>TRUE</Stop>"), 1);
  EXPECT_EQ(stop_of("<Stop>true</Stop>"), 1);
  EXPECT_EQ(stop_of("<Stop>0</Stop>"), 0);
  EXPECT_EQ(stop_of("<Stop>FALSE</Stop>"), 0);
  EXPECT_EQ(stop_of("<Stop/>"), 0);
  EXPECT_EQ(stop_of("<Stop></Stop>"), 0);
  EXPECT_EQ(stop_of("<Stop>maybe</Stop>"), -1);
  // AK declares six members: a seventh is refused, not dropped; so are 17 and 65.
  std::string seven = "<AK A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"0\" X=\"1\"/>";
  SensorMessage m;
  EXPECT_EQ(layout.parse_sensor("<Sen Type=\"TwinKR210\">" + seven + "<IPOC>4</IPOC></Sen>", &m), ParseStatus::kTooManyValues);
  for (int n : {17, 65}) {
    std::string many = "<Sen Type=\"TwinKR210\"><User";
    for (int k = 0; k < n; ++k) many += " v" + std::to_string(k) + "=\"1\"";
    many += "/><IPOC>4</IPOC></Sen>";
    const ParseStatus st = layout.parse_sensor(many, &m);
    if (n > kMaxAttributes) EXPECT_EQ(st, ParseStatus::kTooManyValues) << n;
    else EXPECT_EQ(st, ParseStatus::kOk) << n;  // an undeclared element: ignored, counted
  }
  // An empty datagram is a status, not an answer.
  EXPECT_EQ(layout.parse_sensor("", &m), ParseStatus::kEmpty);
}

TEST(RsiConfig, ConfigsOfEveryShapeAreReadAndBadOnesNamed) {
  // A prolog, a BOM, CRLF line ends, comments: all read.
  std::string kuka = "\xEF\xBB\xBF<?xml version=\"1.0\" encoding=\"utf-8\"?>\r\n<!-- a cell -->\r\n" +
                     config_with(element("DEF_RIst", "DOUBLE", "INTERNAL") + element("DEF_Delay", "LONG", "INTERNAL") +
                                     element("DiL", "LONG", "1"),
                                 element("DEF_EStr", "STRING", "INTERNAL") + element("RKorr.X", "DOUBLE", "1", 1) +
                                     element("DiO", "LONG", "2", 1) + element("DEF_Tech.T2", "DOUBLE", "INTERNAL", 1));
  const RsiConfig c = parse_config(kuka, "kuka.xml");
  EXPECT_EQ(c.receive[0].type, ValueType::kString);
  EXPECT_EQ(c.receive[3].index, kInternal);
  const Layout layout(c);
  EXPECT_TRUE(layout.corrects_cartesian());
  EXPECT_FALSE(layout.corrects_axis(0));
  const auto refused = [](const std::string& text, const std::string& word) {
    try {
      parse_config(text, "bad.xml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("bad.xml:", 0), 0u) << e.what();
    }
  };
  refused(config_with("", element("Stop!", "BOOL", "1")), "Stop!");
  refused(config_with("", element("EK/E1", "DOUBLE", "1")), "EK/E1");
  refused(config_with("", element("AK.A1", "DOUBLE", "INTERNAL")), "INTERNAL");
  refused(config_with("", element("AK.A1", "DOUBLE", "65")), "1..64");
  refused(config_with("", element("AK.A1", "DOUBLE", "1") + element("AK.A2", "DOUBLE", "1")), "already used");
  refused(config_with("", element("DEF_Nothing", "DOUBLE", "INTERNAL")), "DEF_Nothing");
  refused(config_with(element("DEF_EStr", "STRING", "INTERNAL"), element("Stop", "BOOL", "1")), "DEF_EStr");
  refused(config_with("", element("AK.A1", "FLOAT", "1")), "TYPE");
}

}  // namespace
}  // namespace twin::rsi
