/* Reading adisd.conf (INI, libinih): every key through the key table, the first
 * bad line named with its own message (see adisd/config.h). */
#include <errno.h>
#include <ini.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "config_internal.h"
#include "mpcal/user_file.h"

/* The file is read line by line here, not by ini_parse, so that the handler knows the
 * line it is called for (inih reports only the first error's line, while its handler
 * goes on being called for the lines after it) and a line longer than inih's buffer
 * is refused with its own message instead of being split into a syntax error. */
struct ini_reader {
	FILE *f;
	int lineno;
	int overlong_line; /* first line that did not fit the buffer, 0 if none */
};

static char *read_ini_line(char *buf, int size, void *stream)
{
	struct ini_reader *r = stream;
	if (r->overlong_line || !fgets(buf, size, r->f))
		return NULL;
	r->lineno++;
	const size_t n = strlen(buf);
	if (n + 1 == (size_t)size && buf[n - 1] != '\n' && !feof(r->f)) {
		r->overlong_line = r->lineno; /* stop here: the rest of the file is not read */
		return NULL;
	}
	return buf;
}

struct ini_ctx {
	struct adisd_options *o;
	const struct ini_reader *reader;
	char msg[1024];
	int msg_line; /* the line msg is about: the first bad key or value */
};

static int on_ini_key(void *user, const char *section, const char *name, const char *value)
{
	struct ini_ctx *c = user;
	const char *why = "";
	int rc = adisd_config_set_key(c->o, section, name, value, &why);
	if (rc == 0 || c->msg_line)
		return rc == 0;
	c->msg_line = c->reader->lineno;
	if (rc == -2)
		snprintf(c->msg, sizeof(c->msg), "unknown key \"%s\" in section [%s]",
		         adisd_config_quote(name).s, adisd_config_quote(section).s);
	else
		snprintf(c->msg, sizeof(c->msg), "[%s] %s = \"%s\": %s%s",
		         adisd_config_quote(section).s, adisd_config_quote(name).s,
		         adisd_config_quote(value).s, why, adisd_config_number_hint(value));
	return 0;
}

int adisd_options_load_ini(struct adisd_options *o, const char *path, char *err, size_t errlen)
{
	char why[96];
	FILE *f = mpcal_fopen_user_file(path, false, why, sizeof why);
	if (!f) {
		snprintf(err, errlen, "%s: cannot open: %s", adisd_config_quote(path).s, why);
		return MPCAL_EXIT_CONFIG;
	}
	const int rc = adisd_options_read_ini(o, f, path, err, errlen);
	fclose(f);
	return rc;
}

int adisd_options_read_ini(struct adisd_options *o, FILE *f, const char *path, char *err,
                           size_t errlen)
{
	struct ini_reader reader = {f, 0, 0};
	struct ini_ctx c = {o, &reader, "", 0};
	int rc = ini_parse_stream(read_ini_line, &reader, on_ini_key, &c);
	const bool read_error = ferror(reader.f) != 0;
	if (rc == -2) {
		snprintf(err, errlen, "%s: out of memory", path);
		return MPCAL_EXIT_CONFIG;
	}
	if (read_error) {
		snprintf(err, errlen, "%s: read error after line %d", path, reader.lineno);
		return MPCAL_EXIT_CONFIG;
	}
	/* the first problem in the file, whichever kind it is */
	int line = rc > 0 ? rc : 0;
	const char *what = "syntax error (lines are [section], key = value, or # comments)";
	char longmsg[96];
	if (reader.overlong_line && (!line || reader.overlong_line <= line)) {
		line = reader.overlong_line;
		snprintf(longmsg, sizeof longmsg,
		         "line longer than %d characters, the most one takes", ini_max_line - 3);
		what = longmsg;
	} else if (line && c.msg_line == line) {
		what = c.msg;
	}
	if (line) {
		snprintf(err, errlen, "%s:%d: %s", path, line, what);
		return MPCAL_EXIT_CONFIG;
	}
	return 0;
}
