arcnav_add_library(experiments
  SOURCES campaign.cc
  DEPS arcnav::common nlohmann_json::nlohmann_json Threads::Threads)

arcnav_add_test(experiments_test
  SOURCES test/campaign_test.cc
  DEPS arcnav::experiments)
