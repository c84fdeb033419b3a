# Verification tests against closed forms and oracles (label "verification"). Append e.g.
#   kdem_add_test(test_hooke_collision SOURCES test_hooke_collision.cpp)
# See tests/CMakeLists.txt for all options.
kdem_add_test(test_hooke_collision SOURCES test_hooke_collision.cpp LABELS contact)
kdem_add_test(test_hertz_impact SOURCES test_hertz_impact.cpp LABELS contact)
kdem_add_test(test_mindlin_tangential SOURCES test_mindlin_tangential.cpp LABELS contact)
kdem_add_test(test_damping SOURCES test_damping.cpp LABELS contact)
kdem_add_test(test_leave_it_out SOURCES test_leave_it_out.cpp LABELS contact)
kdem_add_test(test_wall_contact SOURCES test_wall_contact.cpp LABELS walls)
kdem_add_test(test_wall_servo SOURCES test_wall_servo.cpp LABELS walls)
