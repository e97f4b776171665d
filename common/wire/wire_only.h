#pragma once

// Included by every header of the wire layer (common/wire/) and the bus (common/bus/).
// Core libraries are compiled with AURORA_CORE_LIBRARY defined (cmake/AuroraCore.cmake):
// they must not know the bus or the lcm-gen types, and this makes the mistake a build error.
#ifdef AURORA_CORE_LIBRARY
#error \
    "a core library (aurora_*_core, no bus) includes a bus or wire header; move the code that needs the bus into the service adapter or the wire layer (common/wire/)"
#endif
