#include <cstdio>
#include "keypose/error.hpp"
int main() { std::printf("keypose %s\n", keypose::version()); return 0; }
