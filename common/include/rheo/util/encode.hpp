#pragma once
// One encoder per target a string can reach: a generated gnuplot script, a shell or Slurm
// batch script, an HTML page, a CSV file, and a message on the terminal. Every string that
// comes from a campaign, a database or the command line goes through one of these on its way
// into such a file; none is written into one by hand (issue 17).
//
// Control characters are the bytes 0x00-0x1f and 0x7f (newline, carriage return, tab, escape,
// ...). They end a line of a script (a gnuplot line that starts with `!` is handed to the
// shell; an `#SBATCH` value with a newline becomes a shell line), so each encoder either
// replaces them (text that is only shown: titles, comments, table cells) or refuses them
// (text that must stay exact: file names, sbatch option values).
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace rheo::util {

/// A string that cannot be encoded for its target without changing its meaning (a file name
/// with a newline in a gnuplot script). what() names the string and the character.
class EncodingError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Whether C is a control character (0x00-0x1f, 0x7f).
constexpr bool is_control_character(char c) {
  const auto u = static_cast<unsigned char>(c);
  return u < 0x20 || u == 0x7f;
}

/// Offset of the first control character of TEXT, or npos.
std::size_t find_control_character(std::string_view text);

/// "a newline (\n)", "a tab (\t)", "control character 0x1b", ... for the control character C.
std::string describe_control_character(char c);

/// TEXT for a message: in double quotes, with backslash, double quote and every control
/// character written as a C escape (\n, \t, \x1b), so that a terminal shows it as it is and
/// an escape sequence in it does nothing. Cut after MAX_BYTES bytes ("...").
std::string printable(std::string_view text, std::size_t max_bytes = 200);

/// TEXT for a terminal (a table cell, a log line): each control character but tab (and
/// newline when KEEP_NEWLINES) written as its C escape (\x1b, \r, \n), so that text read from
/// a worker or a database cannot move the cursor, recolour or clear the screen.
std::string terminal_text(std::string_view text, bool keep_newlines = false);

/// The problem with TEXT if it has a control character: "contains a newline (\n) at byte 6;
/// expected text without control characters, found "short\n#SBATCH"" (no subject: the caller
/// puts its name or JSON pointer before it). nullopt when TEXT has none.
std::optional<std::string> control_character_problem(std::string_view text);

/// Throws EncodingError "WHAT: <control_character_problem>" if TEXT has a control character.
void refuse_control_characters(std::string_view text, std::string_view what);

/// The replacement for a control character in text that is only shown (U+FFFD).
inline constexpr std::string_view kReplacementCharacter = "\xEF\xBF\xBD";

/// TEXT with each control character replaced by U+FFFD.
std::string replace_control_characters(std::string_view text);

// --- gnuplot -------------------------------------------------------------------------------

/// A gnuplot string expression showing TEXT: a single-quoted literal (no escapes, no backquote
/// substitution), control characters replaced by U+FFFD (a newline would end the line and
/// start a command); a text with single quotes is a parenthesised concatenation
/// ('it'."'".'s'), since gnuplot 5.4 splits some runs of doubled quotes ('a''''b'). For
/// titles, labels and after `script_dir.`.
std::string gnuplot_string(std::string_view text);
/// A gnuplot string expression of exactly TEXT, which must have no control
/// character (else EncodingError naming WHAT). For file names.
std::string gnuplot_exact_string(std::string_view text, std::string_view what);
/// TEXT for the rest of a gnuplot comment line: control characters and backslashes (a comment
/// ending in a backslash continues on the next line) replaced by U+FFFD.
std::string gnuplot_comment(std::string_view text);

// --- shell ---------------------------------------------------------------------------------

/// One shell word (bash, sh) of exactly TEXT: single-quoted, ' written as '\''. Newlines are
/// literal inside single quotes; a NUL byte cannot be passed in a word (EncodingError).
std::string shell_quote(std::string_view text);
/// TEXT for the rest of a shell comment line: control characters replaced by U+FFFD.
std::string shell_comment(std::string_view text);

// --- HTML ----------------------------------------------------------------------------------

/// TEXT as HTML character data or a quoted attribute value: & < > " ' as entities, control
/// characters other than tab and newline replaced by U+FFFD.
std::string html_escape(std::string_view text);

// --- CSV (RFC 4180) ------------------------------------------------------------------------

/// Appends TEXT as one CSV field: as it is unless it has a comma, a double quote, CR or LF;
/// then in double quotes with each " doubled (spaces are part of a field: kept as they are).
void append_csv_field(std::string& out, std::string_view text);
/// The same, returned.
std::string csv_field(std::string_view text);

}  // namespace rheo::util
