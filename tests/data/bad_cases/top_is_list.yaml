# Malformed case for the case-layer error table (tests/unit/test_case_bad_inputs.cpp).
- name: bad
- domain: {}
