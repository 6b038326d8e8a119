/* mpcal-can-dbc FILE: writes the DBC of adisd's CAN layout (node id 1) from
 * the signal table; the build runs it to produce adisd.dbc. */
#include <stdio.h>

#include "mpcal/can_layout.h"

int main(int argc, char **argv)
{
	if (argc != 2) {
		fprintf(stderr, "usage: %s OUTPUT.dbc\n", argv[0]);
		return 2;
	}
	FILE *out = fopen(argv[1], "w");
	if (!out) {
		perror(argv[1]);
		return 1;
	}
	int err = mpcal_can_write_dbc(out);
	if (fclose(out) != 0 || err != 0) {
		fprintf(stderr, "%s: write error\n", argv[1]);
		remove(argv[1]);
		return 1;
	}
	return 0;
}
