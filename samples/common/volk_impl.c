/* The samples and tests are the host: they link volk's implementation (Canopy itself does not). */
#include <volk.c>
