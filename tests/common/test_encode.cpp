// The target encoders of rheo/util/encode.hpp (issue 17): each with newlines, quotes,
// backslashes and control characters; gnuplot and sh themselves run the results when they are
// installed, and no text makes them run a command.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rheo/util/encode.hpp"
#include "support/file_text.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace rheo::util;

namespace {

const std::string kFFFD(kReplacementCharacter);

/// The hostile strings every encoder is tried with.
const std::vector<std::string>& hostile() {
  static const std::vector<std::string> texts{
      "plain",
      "it's",
      "two\nlines",
      "p\n!touch pwned\n#",
      "cr\rlf\r\n",
      "tab\there",
      std::string("nul\0byte", 8),
      "esc\x1b[31mred",
      "del\x7f",
      "back\\slash\\",
      "trailing backslash \\",
      "quote\"double\"",
      "''''",
      "'lead",
      "a''''b';print system('touch pwned');#",
      "`touch pwned`",
      "$(touch pwned)",
      "@macro",
      "<script>&amp;</script>",
      "a,b",
      " spaced ",
      "μ_{ext} φ",
  };
  return texts;
}

/// A fresh directory: run() runs a command (with its own redirections) there, pwned() says
/// whether it created `pwned`.
struct Sandbox {
  rheo::test::TempDir temp{"rheo-encode"};
  fs::path dir = temp.path();
  int run(const std::string& command) const {
    return std::system(("cd '" + dir.string() + "' && " + command + " </dev/null").c_str());
  }
  bool pwned() const { return fs::exists(dir / "pwned"); }
};

bool have(const char* program) {
  return std::system((std::string("command -v ") + program + " >/dev/null 2>&1").c_str()) == 0;
}

}  // namespace

TEST(Encode, ControlCharactersAreFoundAndDescribed) {
  EXPECT_EQ(find_control_character("plain"), std::string_view::npos);
  EXPECT_EQ(find_control_character("a\nb"), 1u);
  EXPECT_EQ(find_control_character(std::string_view("x\0", 2)), 1u);
  EXPECT_EQ(find_control_character("\x7f"), 0u);
  EXPECT_EQ(find_control_character("μ"), std::string_view::npos);  // UTF-8 bytes >= 0x80
  EXPECT_EQ(describe_control_character('\n'), "a newline (\\n)");
  EXPECT_EQ(describe_control_character('\x01'), "control character x01");
  const auto problem = control_character_problem("short\n#SBATCH --x");
  ASSERT_TRUE(problem);
  EXPECT_EQ(*problem,
            "contains a newline (\\n) at byte 5; expected text without control characters, "
            "found \"short\\n#SBATCH --x\"");
  EXPECT_FALSE(control_character_problem("fine"));
  try {
    refuse_control_characters("a\tb", "--out");
    FAIL() << "expected EncodingError";
  } catch (const EncodingError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--out: contains a tab (\\t) at byte 1", 0), 0u)
        << e.what();
  }
}

TEST(Encode, PrintableShowsEveryByteWithoutATerminalEffect) {
  EXPECT_EQ(printable("a\"b\\c\nd\x1b[31m"), "\"a\\\"b\\\\c\\nd\\x1b[31m\"");
  EXPECT_EQ(printable("μ"), "\"μ\"");
  EXPECT_EQ(printable("abcdef", 3), "\"abc...\"");
  for (const auto& text : hostile())
    EXPECT_EQ(find_control_character(printable(text)), std::string_view::npos) << text;
}

TEST(Encode, GnuplotStringsHoldNoLineBreakAndNoDoubledQuote) {
  EXPECT_EQ(gnuplot_string("plain"), "'plain'");
  EXPECT_EQ(gnuplot_string("it's"), "('it'.\"'\".'s')");
  EXPECT_EQ(gnuplot_string("''"), "(''.\"'\".''.\"'\".'')");
  EXPECT_EQ(gnuplot_string("a\nb"), "'a" + kFFFD + "b'");
  EXPECT_EQ(gnuplot_string("back\\"), "'back\\'");  // no escape in single quotes
  for (const auto& text : hostile()) {
    const std::string literal = gnuplot_string(text);
    EXPECT_EQ(find_control_character(literal), std::string_view::npos) << text;
    EXPECT_EQ(literal.find("''''"), std::string::npos) << literal;
  }
  EXPECT_EQ(gnuplot_exact_string("figures/mu's", "--out"), "('figures/mu'.\"'\".'s')");
  EXPECT_THROW(gnuplot_exact_string("p\n!touch pwned\n#", "--out"), EncodingError);
  EXPECT_EQ(gnuplot_comment("end \\"), "end " + kFFFD);
  EXPECT_EQ(gnuplot_comment("a\nb"), "a" + kFFFD + "b");
}

TEST(Encode, GnuplotPrintsEachStringAsItIsAndRunsNothing) {
  if (!have("gnuplot")) GTEST_SKIP() << "gnuplot not installed";
  Sandbox box;
  std::string script;
  for (const auto& text : hostile()) {
    script += "# " + gnuplot_comment(text) + "\n";
    script += "print " + gnuplot_string(text) + "\n";
  }
  std::ofstream(box.dir / "t.gp") << script;
  EXPECT_EQ(box.run("gnuplot t.gp > /dev/null 2> out.txt"), 0) << script;
  EXPECT_FALSE(box.pwned()) << script;
  const std::string printed = rheo::test::read_file(box.dir / "out.txt");
  // Every string was one print: its text, control characters replaced, on its own line.
  std::istringstream lines(printed);
  std::string line;
  std::size_t k = 0;
  while (std::getline(lines, line) && k < hostile().size())
    EXPECT_EQ(line, replace_control_characters(hostile()[k++]));
  EXPECT_EQ(k, hostile().size()) << printed;
}

TEST(Encode, ShellWordsAreExactAndRunNothing) {
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_THROW(shell_quote(std::string("a\0b", 3)), EncodingError);
  Sandbox box;
  std::string script;
  for (const auto& text : hostile()) {
    if (text.find('\0') != std::string::npos) continue;
    script += "# " + shell_comment(text) + "\n";
    script += "printf '%s|' " + shell_quote(text) + "\n";
  }
  std::ofstream(box.dir / "t.sh") << script;
  EXPECT_EQ(box.run("sh t.sh > out.txt 2>/dev/null"), 0) << script;
  EXPECT_FALSE(box.pwned()) << script;
  std::string expected;
  for (const auto& text : hostile())
    if (text.find('\0') == std::string::npos) expected += text + "|";
  EXPECT_EQ(rheo::test::read_file(box.dir / "out.txt"), expected);
  for (const auto& text : hostile())
    EXPECT_EQ(shell_comment(text).find('\n'), std::string::npos) << text;
}

TEST(Encode, HtmlEscapesMarkupAndQuotes) {
  EXPECT_EQ(html_escape("<a href=\"x\">it's & more</a>"),
            "&lt;a href=&quot;x&quot;&gt;it&#39;s &amp; more&lt;/a&gt;");
  EXPECT_EQ(html_escape("a\nb\tc"), "a\nb\tc");
  EXPECT_EQ(html_escape("esc\x1b"), "esc" + kFFFD);
  EXPECT_EQ(html_escape(std::string("n\0", 2)), "n" + kFFFD);
  EXPECT_EQ(html_escape("back\\slash"), "back\\slash");
  for (const auto& text : hostile()) {
    const std::string html = html_escape(text);
    EXPECT_EQ(html.find_first_of("<>\"'"), std::string::npos) << text;
  }
}

TEST(Encode, CsvFieldsFollowRfc4180) {
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_field("cr\r"), "\"cr\r\"");
  EXPECT_EQ(csv_field(" padded "), " padded ");
  EXPECT_EQ(csv_field("back\\slash"), "back\\slash");
  std::string row;
  append_csv_field(row, "x");
  row += ',';
  append_csv_field(row, "y\"");
  EXPECT_EQ(row, "x,\"y\"\"\"");
}

TEST(Encode, CsvFieldsReadBackAsTheyWere) {
  // A minimal RFC 4180 reader: every hostile field survives a round trip.
  auto parse = [](const std::string& line) {
    std::vector<std::string> fields(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted) {
        if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
          fields.back() += '"';
          ++i;
        } else if (c == '"') {
          quoted = false;
        } else {
          fields.back() += c;
        }
      } else if (c == '"') {
        quoted = true;
      } else if (c == ',') {
        fields.emplace_back();
      } else {
        fields.back() += c;
      }
    }
    return fields;
  };
  std::string line;
  for (std::size_t k = 0; k < hostile().size(); ++k) {
    if (k) line += ',';
    append_csv_field(line, hostile()[k]);
  }
  EXPECT_EQ(parse(line), hostile());
}

TEST(Encode, TerminalTextShowsControlCharactersAsEscapes) {
  EXPECT_EQ(terminal_text("a\x1b[2Jb"), "a\\x1b[2Jb");
  EXPECT_EQ(terminal_text("cr\rnl\ntab\t"), "cr\\rnl\\ntab\t");
  EXPECT_EQ(terminal_text("line\nnext", true), "line\nnext");
  EXPECT_EQ(terminal_text("μ"), "μ");
  for (const auto& text : hostile()) {
    const std::string shown = terminal_text(text);
    for (char c : shown) EXPECT_TRUE(!is_control_character(c) || c == '\t') << text;
  }
}
