// UTF-8 validity and escaping: public, since every program that prints a report needs it.
#pragma once

#include "mien/utf8.hpp"
