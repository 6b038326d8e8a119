/* The process exit codes of adisd and mpcal, sysexits.h style, so that a
 * script or systemd tells "your file is wrong" from "the device is missing"
 * the same way for both programs. Values are those of <sysexits.h> (which
 * not every C library ships); a program adds its own codes below 64 only
 * (mpcal: 3, a fit that ran but cannot be trusted). */
#ifndef MPCAL_EXIT_CODES_H
#define MPCAL_EXIT_CODES_H

#define MPCAL_EXIT_OK          0
#define MPCAL_EXIT_USAGE       64 /* EX_USAGE: bad command line */
#define MPCAL_EXIT_DATAERR     65 /* EX_DATAERR: input malformed (a bad calibration file) */
#define MPCAL_EXIT_NOINPUT     66 /* EX_NOINPUT: an input file cannot be opened */
#define MPCAL_EXIT_UNAVAILABLE 69 /* EX_UNAVAILABLE: sensor or device unavailable */
#define MPCAL_EXIT_SOFTWARE    70 /* EX_SOFTWARE: internal error */
#define MPCAL_EXIT_CANTCREAT   73 /* EX_CANTCREAT: an output file cannot be created */
#define MPCAL_EXIT_IOERR       74 /* EX_IOERR: read or write failed */
#define MPCAL_EXIT_CONFIG      78 /* EX_CONFIG: configuration error */

#endif
