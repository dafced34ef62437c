arcnav_add_library(experiments
  SOURCES campaign.cc campaign_dir.cc merge.cc
  DEPS arcnav::common nlohmann_json::nlohmann_json Threads::Threads)

arcnav_add_test(experiments_test
  SOURCES test/campaign_test.cc test/campaign_dir_test.cc test/merge_test.cc
  DEPS arcnav::experiments)
