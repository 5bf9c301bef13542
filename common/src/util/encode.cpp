// The encoders of rheo/util/encode.hpp.
#include "rheo/util/encode.hpp"

#include <cstdio>

namespace rheo::util {
namespace {

std::string hex_byte(char c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
  return buf;
}

/// TEXT with each control character replaced by U+FFFD and each byte in ALSO too.
std::string replace(std::string_view text, std::string_view also = {}) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (is_control_character(c) || also.find(c) != std::string_view::npos) {
      out += kReplacementCharacter;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

std::size_t find_control_character(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i)
    if (is_control_character(text[i])) return i;
  return std::string_view::npos;
}

std::string describe_control_character(char c) {
  switch (c) {
    case '\n':
      return "a newline (\\n)";
    case '\r':
      return "a carriage return (\\r)";
    case '\t':
      return "a tab (\\t)";
    case '\0':
      return "a NUL byte (\\0)";
    case '\x1b':
      return "an escape character (\\x1b)";
    default:
      return "control character " + hex_byte(c).substr(1);
  }
}

std::string printable(std::string_view text, std::size_t max_bytes) {
  std::string out = "\"";
  const bool cut = text.size() > max_bytes;
  if (cut) text = text.substr(0, max_bytes);
  for (char c : text) {
    switch (c) {
      case '\\':
        out += "\\\\";
        break;
      case '"':
        out += "\\\"";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        out += is_control_character(c) ? hex_byte(c) : std::string(1, c);
    }
  }
  return out + (cut ? "...\"" : "\"");
}

std::string terminal_text(std::string_view text, bool keep_newlines) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (!is_control_character(c) || c == '\t' || (keep_newlines && c == '\n')) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      out += hex_byte(c);
    }
  }
  return out;
}

std::optional<std::string> control_character_problem(std::string_view text) {
  const std::size_t at = find_control_character(text);
  if (at == std::string_view::npos) return std::nullopt;
  return "contains " + describe_control_character(text[at]) + " at byte " + std::to_string(at) +
         "; expected text without control characters, found " + printable(text, 60);
}

void refuse_control_characters(std::string_view text, std::string_view what) {
  if (auto problem = control_character_problem(text))
    throw EncodingError(std::string(what) + ": " + *problem);
}

std::string replace_control_characters(std::string_view text) {
  return replace(text);
}

std::string gnuplot_string(std::string_view text) {
  const std::string shown = replace(text);
  if (shown.find('\'') == std::string::npos) return "'" + shown + "'";
  // gnuplot 5.4's lexer ends a single-quoted string early at some runs of doubled quotes
  // ('a''''b' is "a'" and a stray 'b'), so each quote is its own double-quoted piece, joined
  // with `.`: ('it'."'".'s'). "'" holds no backslash or backquote, which double quotes expand.
  std::string out = "('";
  for (char c : shown) out += c == '\'' ? std::string("'.\"'\".'") : std::string(1, c);
  return out + "')";
}

std::string gnuplot_exact_string(std::string_view text, std::string_view what) {
  refuse_control_characters(text, what);
  return gnuplot_string(text);
}

std::string gnuplot_comment(std::string_view text) {
  return replace(text, "\\");
}

std::string shell_quote(std::string_view text) {
  if (text.find('\0') != std::string_view::npos)
    throw EncodingError("shell word " + printable(text, 60) +
                        ": contains a NUL byte (\\0), which no shell word can hold");
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'')
      quoted += "'\\''";
    else
      quoted += c;
  }
  return quoted + "'";
}

std::string shell_comment(std::string_view text) {
  return replace(text);
}

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      case '\n':
      case '\t':
        out += c;
        break;
      default:
        if (is_control_character(c)) {
          out += kReplacementCharacter;
        } else {
          out += c;
        }
    }
  }
  return out;
}

void append_csv_field(std::string& out, std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
    out += text;
    return;
  }
  out += '"';
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

std::string csv_field(std::string_view text) {
  std::string out;
  append_csv_field(out, text);
  return out;
}

}  // namespace rheo::util
