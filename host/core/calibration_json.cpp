#include "core/calibration_json.hpp"

#include "core/errors.hpp"

#include "mpcal/calib_grammar.h"
#include "mpcal/quote.h"

#include <cstring>
#include <vector>

namespace mpcal
{

using json = nlohmann::ordered_json;

namespace
{

// Builds the document from nlohmann's SAX events and refuses, as adisd's parser
// does, what the grammar forbids beyond RFC 8259: nlohmann itself takes
// duplicate keys (the last wins), any depth and any number of values.
class StrictBuilder
{
      public:
	explicit StrictBuilder(json &root) : root_(root)
	{
	}
	std::string why;   // empty until refused
	size_t why_at = 0; // byte offset, when known
	bool at_known = false;

	bool null()
	{
		return put(json(nullptr));
	}
	bool boolean(bool v)
	{
		return put(json(v));
	}
	bool number_integer(json::number_integer_t v)
	{
		return put(json(v));
	}
	bool number_unsigned(json::number_unsigned_t v)
	{
		return put(json(v));
	}
	bool number_float(json::number_float_t v, const json::string_t &written)
	{
		if (written.size() > MPCAL_CALIB_MAX_NUMBER_CHARS)
			return refuse("number longer than " +
			              std::to_string(MPCAL_CALIB_MAX_NUMBER_CHARS) + " characters");
		return put(json(v));
	}
	bool string(json::string_t &v)
	{
		return put(json(std::move(v)));
	}
	bool binary(json::binary_t &)
	{
		return refuse("binary value");
	}
	bool start_object(std::size_t)
	{
		return open(json::object());
	}
	bool start_array(std::size_t)
	{
		return open(json::array());
	}
	bool end_object()
	{
		open_.pop_back();
		return true;
	}
	bool end_array()
	{
		open_.pop_back();
		return true;
	}
	bool key(json::string_t &k)
	{
		if (!count())
			return false;
		if (open_.back()->contains(k))
			return refuse("duplicate key");
		key_ = std::move(k);
		return true;
	}
	bool parse_error(std::size_t position, const std::string &,
	                 const nlohmann::detail::exception &e)
	{
		// nlohmann's message without its "[json.exception.parse_error.101] " tag
		const char *what = e.what(), *tag_end = std::strstr(what, "] ");
		why = tag_end ? tag_end + 2 : what;
		// its position counts from 1 the character that did not fit
		why_at = position > 0 ? position - 1 : 0;
		at_known = true;
		return false;
	}

      private:
	json &root_;
	std::vector<json *> open_; // the containers being filled, innermost last
	std::string key_;          // of the member being read, in an object
	size_t nodes_ = 0;

	bool refuse(const std::string &w)
	{
		why = w;
		return false;
	}
	// as adisd's parser allocates: every value and every key one node
	bool count()
	{
		if (++nodes_ > MPCAL_CALIB_MAX_NODES)
			return refuse(
			    "more than " + std::to_string(MPCAL_CALIB_MAX_NODES) +
			    " values and keys (the calibration file is larger than expected)");
		return true;
	}
	json *place(json &&v)
	{
		if (open_.empty()) {
			root_ = std::move(v);
			return &root_;
		}
		json &top = *open_.back();
		if (top.is_array()) {
			top.push_back(std::move(v));
			return &top.back();
		}
		json &slot = top[key_];
		slot = std::move(v);
		return &slot;
	}
	bool put(json &&v)
	{
		if (!count())
			return false;
		place(std::move(v));
		return true;
	}
	bool open(json &&container)
	{
		if (open_.size() >= MPCAL_CALIB_MAX_DEPTH)
			return refuse("nesting deeper than " +
			              std::to_string(MPCAL_CALIB_MAX_DEPTH) + " levels");
		if (!count())
			return false;
		// a container's parent never grows while the container is open, so the
		// pointer stays valid until its end event
		open_.push_back(place(std::move(container)));
		return true;
	}
};

// The offset of the first key written with an escape sequence, or npos. In text
// that is otherwise valid JSON, a string followed by ':' is a key; in other text
// the parser refuses anyway.
size_t escaped_key_at(std::string_view t)
{
	for (size_t i = 0; i < t.size(); ++i) {
		if (t[i] != '"')
			continue;
		const size_t start = i;
		bool escaped = false;
		for (++i; i < t.size() && t[i] != '"'; ++i)
			if (t[i] == '\\') {
				escaped = true;
				++i;
			}
		size_t after = i + 1;
		while (after < t.size() && std::strchr(" \t\r\n", t[after]) && t[after] != '\0')
			++after;
		if (escaped && after < t.size() && t[after] == ':')
			return start;
	}
	return std::string_view::npos;
}

[[noreturn]] void refuse_at(const std::string &name, std::string_view t, size_t at,
                            const std::string &why)
{
	size_t line = 1, col = 1;
	for (size_t i = 0; i < at && i < t.size(); ++i) {
		if (t[i] == '\n') {
			++line;
			col = 1;
		} else {
			++col;
		}
	}
	throw InputError(name + ": not a valid mpcal calibration file: line " +
	                 std::to_string(line) + ", column " + std::to_string(col) + ": " + why);
}

} // namespace

json parse_calibration_json(std::string_view text, const std::string &name)
{
	if (text.size() >= static_cast<size_t>(MPCAL_CALIB_MAX_FILE_BYTES))
		throw InputError(
		    name + ": not a valid mpcal calibration file: " + std::to_string(text.size()) +
		    " bytes, a calibration file is shorter than " +
		    std::to_string(MPCAL_CALIB_MAX_FILE_BYTES));
	if (text.substr(0, 3) == "\xEF\xBB\xBF")
		refuse_at(name, text, 0,
		          "a UTF-8 byte-order mark at the start (JSON text has none)");
	// nlohmann ends the text at a NUL and would take what came before it
	if (const size_t nul = text.find('\0'); nul != std::string_view::npos)
		refuse_at(name, text, nul, "NUL byte");
	if (const size_t k = escaped_key_at(text); k != std::string_view::npos)
		refuse_at(name, text, k, "escape sequence in an object key");
	json root;
	StrictBuilder b(root);
	try {
		json::sax_parse(text.begin(), text.end(), &b);
	} catch (const std::bad_alloc &) {
		throw;
	} catch (const std::exception &e) {
		// a SAX parse reports through parse_error; anything else is refused too
		b.why = e.what();
	}
	if (!b.why.empty()) {
		char shown[4 * 96 + 32];
		mpcal_quote(shown, sizeof shown, b.why.data(), b.why.size(), 96);
		if (b.at_known)
			refuse_at(name, text, b.why_at, shown);
		throw InputError(name + ": not a valid mpcal calibration file: " + shown);
	}
	return root;
}

} // namespace mpcal
