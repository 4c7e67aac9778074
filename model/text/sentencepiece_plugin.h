// The C interface of the SentencePiece plugin (libkinema_sentencepiece.so, built from
// sentencepiece_plugin.cc), which model/text/t5_tokenizer.cc loads at run time.
//
// Why a plugin: Debian's libsentencepiece carries its own copy of protobuf-lite 3.14 with every
// symbol exported, and LibTorch loads libprotobuf 3.21. Linked into one program, the two bind to
// each other's symbols: the program crashes while libraries initialise, or protobuf refuses the
// version. Loaded with dlopen(RTLD_LOCAL | RTLD_DEEPBIND), the plugin and its libsentencepiece
// resolve their symbols among themselves first and stay out of the program's global scope, so
// each copy of protobuf keeps to its own. Only plain C types cross this interface.
#pragma once

#include <cstddef>

extern "C" {

// Loads a SentencePiece model file. Returns a handle, or null with the reason in `error`
// (NUL-terminated, at most error_size bytes).
using KinemaSpmLoad = void* (*)(const char* path, char* error, size_t error_size);
// Frees a handle from KinemaSpmLoad.
using KinemaSpmFree = void (*)(void* handle);
// Encodes `size` bytes of text into piece ids. Returns the number of ids (copying at most
// `capacity` of them to `ids`; call again with more room when it returns more), or -1 with the
// reason in `error`.
using KinemaSpmEncode = long (*)(const void* handle, const char* text, size_t size, int* ids,
                                 size_t capacity, char* error, size_t error_size);
// The id of a piece (the unknown id if there is no such piece).
using KinemaSpmPieceToId = int (*)(const void* handle, const char* piece);
// Copies the piece of `id` (NUL-terminated, at most capacity bytes); returns its length.
using KinemaSpmIdToPiece = size_t (*)(const void* handle, int id, char* piece, size_t capacity);
// The number of pieces of the model.
using KinemaSpmPieceCount = int (*)(const void* handle);
}
