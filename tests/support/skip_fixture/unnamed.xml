<?xml version="1.0" encoding="UTF-8"?>
<!-- scripts/check-skips fixture: a test exited 77 without saying what it needs (check-skips must fail). -->
<testsuite name="fixture" tests="1" failures="0" disabled="0" skipped="1">
	<testcase name="suite: skips for no stated reason" classname="x" time="0" status="notrun">
		<skipped message="SKIP_RETURN_CODE=77"/>
		<system-out>nothing to see
</system-out>
	</testcase>
</testsuite>
