# Verification tests against closed forms and oracles (label "verification"). Append e.g.
#   kdem_add_test(test_hooke_collision SOURCES test_hooke_collision.cpp)
# See tests/CMakeLists.txt for all options.
