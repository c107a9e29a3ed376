# Out-of-process tests: the real binaries, and clients in other languages.
