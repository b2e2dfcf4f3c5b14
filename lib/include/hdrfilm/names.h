// One table per option that names a method, operator or mode: the enum
// value and the name a user types.  parse_name, name_of and name_list serve
// every such option (hdrbloom --method, hdrtonemap --op, --nonfinite, ...),
// so the names, the messages and --help cannot drift apart.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace hdrfilm {

template <class E> struct Name {
    E value;
    const char* name;
};

/// The value named `s` (exact match); false when no entry has that name.
template <class E, size_t N>
bool parse_name(const Name<E> (&table)[N], std::string_view s, E& out)
{
    for (const auto& t : table)
        if (s == t.name) {
            out = t.value;
            return true;
        }
    return false;
}

/// The name of `v`, or "?" if the table lacks it.
template <class E, size_t N> const char* name_of(const Name<E> (&table)[N], E v)
{
    for (const auto& t : table)
        if (t.value == v)
            return t.name;
    return "?";
}

/// "a, b, c or d": the names in table order, for messages.
template <class E, size_t N> std::string name_list(const Name<E> (&table)[N])
{
    std::string s;
    for (size_t i = 0; i < N; ++i) {
        if (i)
            s += i + 1 == N ? " or " : ", ";
        s += table[i].name;
    }
    return s;
}

}  // namespace hdrfilm
