// Names of enum values: one table per enum, used alike to read a name (an
// option, a file attribute), to list the choices (help text, messages) and
// to name a value (notes, metadata). A value's first entry is its name;
// later entries for it are aliases that are read but never listed.
//
//   inline constexpr Named<Wrap> wrap_names[] = { { "black", Wrap::black }, ... };
//   Wrap w = parse_named(wrap_names, text, "wrap mode");  // usage Error if unknown
//   const char* n = name_of(wrap_names, w);
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "texkit/core/error.h"

namespace texkit {

template <class E> struct Named {
    const char* name;
    E value;
};

template <class E, std::size_t N>
std::optional<E> find_named(const Named<E> (&table)[N], const std::string& text)
{
    for (const Named<E>& n : table)
        if (text == n.name)
            return n.value;
    return std::nullopt;
}

template <class E, std::size_t N> const char* name_of(const Named<E> (&table)[N], E value)
{
    for (const Named<E>& n : table)
        if (n.value == value)
            return n.name;
    return "?";
}

// "a, b or c": every value's name, aliases left out.
template <class E, std::size_t N> std::string choices(const Named<E> (&table)[N])
{
    std::string out;
    std::size_t listed = 0, count = 0;
    for (std::size_t i = 0; i < N; ++i)
        if (name_of(table, table[i].value) == table[i].name)
            ++count;
    for (std::size_t i = 0; i < N; ++i) {
        if (name_of(table, table[i].value) != table[i].name)
            continue; // an alias
        out += listed == 0 ? "" : listed + 1 == count ? " or " : ", ";
        out += table[i].name;
        ++listed;
    }
    return out;
}

// The value named `text`; a usage Error "unknown WHAT 'text' (use a, b or
// c)" otherwise. `what` names the thing asked for: "wrap mode", "--wrap".
template <class E, std::size_t N>
E parse_named(const Named<E> (&table)[N], const std::string& text, const std::string& what)
{
    if (auto v = find_named(table, text))
        return *v;
    throw usage_error("unknown " + what + " '" + text + "' (use " + choices(table) + ")");
}

} // namespace texkit
