// Errors the engine raises. The bindings map InputError to Python's ValueError
// and Cancelled to intaglio_native.Cancelled; messages name the bad element.
#pragma once
#include <cstdio>
#include <stdexcept>
#include <string>

namespace intaglio {

// Bad input from the caller: the message says what and where
// ("triangle 17 has a NaN vertex").
struct InputError : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

// A number as error messages write it ("%g": 0.5, 1e-07, nan).
inline std::string num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

// The caller asked us to stop (cancel flag, progress callback, Ctrl-C).
struct Cancelled : std::runtime_error {
    Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace intaglio
