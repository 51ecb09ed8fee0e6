# Empties the fuzzers' work folder ROOT and makes ROOT/<target> for each of TARGETS (a list), so
# that every fuzz.<target> run starts from its committed corpus alone.
file(REMOVE_RECURSE ${ROOT})
foreach(target IN LISTS TARGETS)
  file(MAKE_DIRECTORY ${ROOT}/${target})
endforeach()
