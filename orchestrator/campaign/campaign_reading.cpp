// Reading a campaign: the file (load_campaign: a bounded regular file) and its text
// (campaign_from_text: JSON syntax errors as line:column, keys given twice).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "campaign_detail.hpp"
#include "campaign_diagnostics.hpp"
#include "rheo/campaign.hpp"
#include "rheo/json_limits.hpp"
#include "rheo/json_schema.hpp"

namespace rheo {
namespace {

using campaign_detail::line_and_column;
using nlohmann::json;

// The parser's message without its "[json.exception.parse_error.101] parse error at ..." prefix.
std::string syntax_message(const json::parse_error& error) {
  std::string what = error.what();
  if (auto pos = what.find("syntax error"); pos != std::string::npos) return what.substr(pos);
  if (auto pos = what.find("] "); pos != std::string::npos) return what.substr(pos + 2);
  return what;
}

// Offset of the first number token spelled TOKEN in TEXT outside string literals (the start
// of TEXT if there is none).
std::size_t number_token_offset(const std::string& text, const std::string& token) {
  if (token.empty()) return 0;
  auto is_number_char = [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '+' || c == '.' ||
           c == 'e' || c == 'E';
  };
  const auto found = find_outside_json_strings(text, [&](std::size_t i) {
    return (i == 0 || !is_number_char(text[i - 1])) && text.compare(i, token.size(), token) == 0 &&
           (i + token.size() == text.size() || !is_number_char(text[i + token.size()]));
  });
  return found.value_or(0);
}

// Finds keys named twice in one object: the parser keeps the last value silently, which would
// drop, say, the first of two "mu_ext" lists without a word.
class DuplicateKeyFinder : public json::json_sax_t {
 public:
  const std::vector<std::string>& duplicates() const { return duplicates_; }

  bool null() override { return value_done(); }
  bool boolean(bool) override { return value_done(); }
  bool number_integer(number_integer_t) override { return value_done(); }
  bool number_unsigned(number_unsigned_t) override { return value_done(); }
  bool number_float(number_float_t, const string_t&) override { return value_done(); }
  bool string(string_t&) override { return value_done(); }
  bool binary(binary_t&) override { return value_done(); }
  bool start_object(std::size_t) override {
    stack_.push_back({true, {}, {}, 0});
    return true;
  }
  bool key(string_t& name) override {
    Frame& frame = stack_.back();
    frame.key = name;
    if (!frame.keys.insert(name).second) duplicates_.push_back(pointer());
    return true;
  }
  bool end_object() override {
    stack_.pop_back();
    return value_done();
  }
  bool start_array(std::size_t) override {
    stack_.push_back({false, {}, {}, 0});
    return true;
  }
  bool end_array() override {
    stack_.pop_back();
    return value_done();
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }

 private:
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;
    std::size_t index;
  };
  bool value_done() {
    if (!stack_.empty() && !stack_.back().object) ++stack_.back().index;
    return true;
  }
  std::string pointer() const {
    std::string out;
    for (const auto& frame : stack_) {
      out +=
          "/" + (frame.object ? escape_json_pointer_token(frame.key) : std::to_string(frame.index));
    }
    return out;
  }
  std::vector<Frame> stack_;
  std::vector<std::string> duplicates_;
};

}  // namespace

Campaign campaign_from_text(const std::string& text, const std::string& source) {
  if (auto at = json_depth_exceeded_at(text)) {
    throw CampaignError(source,
                        {{line_and_column(text, *at), "not valid JSON: " + json_depth_message()}});
  }
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    const std::size_t offset = e.byte == 0 ? 0 : e.byte - 1;
    throw CampaignError(source,
                        {{line_and_column(text, offset), "not valid JSON: " + syntax_message(e)}});
  } catch (const json::out_of_range& e) {
    // A number beyond the range of a double (1e400): the parser names the token, not where it
    // is; the first token of that spelling is the one it stopped at.
    const std::string what = e.what();
    std::string token;
    if (auto open = what.find('\''); open != std::string::npos) {
      if (auto close = what.find('\'', open + 1); close != std::string::npos) {
        token = what.substr(open + 1, close - open - 1);
      }
    }
    throw CampaignError(source, {{line_and_column(text, number_token_offset(text, token)),
                                  "not valid JSON: number " + token +
                                      " is out of range; expected a finite number of magnitude "
                                      "below 1.8e308"}});
  }
  DuplicateKeyFinder finder;
  json::sax_parse(text, &finder);
  std::vector<CampaignIssue> issues;
  for (const auto& where : finder.duplicates()) {
    issues.push_back({where,
                      "duplicate key; expected each key once in an object (only the last "
                      "value would be used)"});
  }
  return campaign_detail::campaign_from_document(doc, source, std::move(issues),
                                                 campaign_detail::Expansion::jobs);
}

Campaign load_campaign(const std::filesystem::path& file) {
  const std::string name = file.string();
  auto fail = [&](const std::string& message) -> CampaignError {
    return CampaignError(name, {{"", message}});
  };
  // Only a regular file of bounded size: a directory, a FIFO (which would block) or a device
  // such as /dev/zero (which never ends) is refused before anything is read.
  struct stat st {};
  if (::stat(name.c_str(), &st) != 0) {
    throw fail(std::string("cannot open for reading: ") + std::strerror(errno));
  }
  auto kind_of = [](mode_t mode) -> std::string {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
  };
  if (!S_ISREG(st.st_mode)) {
    throw fail("is " + kind_of(st.st_mode) + "; expected a campaign JSON file");
  }
  const int fd = ::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw fail(std::string("cannot open for reading: ") + std::strerror(errno));
  std::string text;
  bool too_big = false;
  int read_errno = 0;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    read_errno = EINVAL;
  } else {
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        read_errno = errno;
        break;
      }
      if (n == 0) break;
      if (text.size() + static_cast<std::size_t>(n) > kMaxCampaignBytes) {
        too_big = true;
        break;
      }
      text.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  if (read_errno != 0) throw fail(std::string("cannot read: ") + std::strerror(read_errno));
  if (too_big) {
    throw fail("larger than " + std::to_string(kMaxCampaignBytes >> 20) +
               " MiB; expected a campaign JSON file (a real one is a few kB)");
  }
  return campaign_from_text(text, name);
}

}  // namespace rheo
