// Threads belong to the edges, never to core/.
#include <thread>
