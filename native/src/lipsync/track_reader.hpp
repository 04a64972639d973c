// Reading speech timing tracks. Every error is an Error(MIEN_ERROR_PARSE) whose message starts
// with "origin:line:column: ", as requirement files' errors do; a byte-order mark and Windows
// line endings are accepted everywhere.
#pragma once

#include <string>

#include "lipsync/track.hpp"

namespace mien::lipsync {

// The format from the file name's extension: .tsv/.txt (Rhubarb TSV), .json (Rhubarb JSON),
// .xml (Rhubarb XML), .pgo (Papagayo), .pg2 (Papagayo JSON), .dat (Moho switch). Throws
// Error(MIEN_ERROR_INVALID_ARGUMENT) for another extension.
std::string format_of_path(const std::string& path);

// `fps` is needed for a Moho switch file only (it holds frame numbers and no rate); the
// formats in seconds ignore it, Papagayo's carry their own.
Track read_track(const std::string& text, const std::string& origin, const std::string& format, double fps);

// The file at `path`, its format from its name. Throws Error(MIEN_ERROR_IO) when it cannot be
// read; a file over 16 MiB is refused (a track of an hour is about 1 MiB).
Track read_track_file(const std::string& path, double fps);

// Readers of each format (track_reader.cpp dispatches).
Track read_rhubarb_tsv(const std::string& text, const std::string& origin);
Track read_rhubarb_json(const std::string& text, const std::string& origin);
Track read_rhubarb_xml(const std::string& text, const std::string& origin);
Track read_papagayo_pgo(const std::string& text, const std::string& origin);
Track read_papagayo_pg2(const std::string& text, const std::string& origin);
Track read_moho_dat(const std::string& text, const std::string& origin, double fps);

}  // namespace mien::lipsync
