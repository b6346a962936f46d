# Benchmarks, one folder per concern: built with the tests, run by hand (see README). Some
# register a short smoke run as a ctest test that asserts they work, never how fast.
endoservo_add_subdirectories(tests/benchmarks)
