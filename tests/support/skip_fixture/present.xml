<?xml version="1.0" encoding="UTF-8"?>
<!-- scripts/check-skips fixture: a test skipped for data that IS in this folder (check-skips must fail). -->
<testsuite name="fixture" tests="1" failures="0" disabled="0" skipped="1">
	<testcase name="suite: needs a file that is present" classname="x" time="0" status="notrun">
		<skipped message="SKIP_RETURN_CODE=77"/>
		<system-out>x.cc:10: MESSAGE: SKIPPED (needs data:present.xml): ../shared/data/present.xml is not on this machine
</system-out>
	</testcase>
</testsuite>
