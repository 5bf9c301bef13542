# tests for campaign
