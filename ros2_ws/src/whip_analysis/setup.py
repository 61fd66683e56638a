from setuptools import find_packages, setup

package_name = 'whip_analysis'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        "The paper's analyses, reports and figures, without ROS: Tables 1-2, Figures 2, "
        '7, 8, pictures of bags and search logs.'
    ),
    license='Apache-2.0',
)
